"""The one time limit of the tests: a guard against a hang, never a speed check.

A test that waits (for a subprocess, a file, a signal's effect) waits for the event itself; it gives
up only after :data:`HANG_GUARD` seconds, long enough that no machine, however loaded, takes that
long for what the tests run (the slowest subprocess of the suite takes minutes, not half an hour,
on the project's 2 shared cores): a test fails because something hangs or is wrong, never because
the machine is slow. ``tests/test_checkout.py`` checks that every timeout and deadline in tests/ is it.
"""

HANG_GUARD = 1800
"""Seconds after which a wait in a test is taken to hang."""
