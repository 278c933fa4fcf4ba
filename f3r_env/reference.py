"""Moved to :mod:`f3r_validate.reference`; this alias stays for existing imports (``f3r_env.reference`` *is*
that module: every name, the private ones included, and a monkeypatch of one reaches the other)."""

import sys

import f3r_validate.reference

sys.modules[__name__] = f3r_validate.reference
