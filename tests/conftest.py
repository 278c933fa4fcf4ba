"""Shared test set-up: headless rendering, the repository root on sys.path, and repeatable
property-based tests.

Hypothesis draws the same examples on every run (profile ``repeatable``, the default), so the
suite passes or fails the same way each time; ``HYPOTHESIS_PROFILE=explore`` draws new ones, to
search for failures (a failing example is stored in ``.hypothesis/`` and replayed first).
"""

import os
import sys
from pathlib import Path

from hypothesis import settings

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must be set before mujoco renders
ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))
