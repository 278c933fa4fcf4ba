"""Moved to :mod:`f3r_validate.run`; this alias stays for existing imports (``f3r_env.validate`` *is*
that module: every name, the private ones included, and a monkeypatch of one reaches the other) and for
the command ``python -m f3r_env.validate``, which runs ``python -m f3r_validate`` under its old name."""

import sys

import f3r_validate.run

if __name__ == "__main__":
    sys.exit(f3r_validate.run.main(prog="python -m f3r_env.validate"))
sys.modules[__name__] = f3r_validate.run
