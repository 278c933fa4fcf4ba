"""Moved to :mod:`f3r_validate.report`; this alias stays for existing imports (``f3r_env.validation_report`` *is*
that module: every name, the private ones included, and a monkeypatch of one reaches the other)."""

import sys

import f3r_validate.report

sys.modules[__name__] = f3r_validate.report
