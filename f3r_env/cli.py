"""Moved to :mod:`f3r_eval.cli`; this alias stays for existing imports (``f3r_env.cli`` *is* that
module: every name, the private ones included, and a monkeypatch of one reaches the other)."""

import sys

import f3r_eval.cli

sys.modules[__name__] = f3r_eval.cli
