"""Moved to :mod:`f3r_eval.wrappers`; this alias stays for existing imports (``f3r_env.wrappers`` *is* that
module: every name, the private ones included, and a monkeypatch of one reaches the other)."""

import sys

import f3r_eval.wrappers

sys.modules[__name__] = f3r_eval.wrappers
