"""What machine a measurement ran on, for the records that scripts write beside their figures."""

from __future__ import annotations

import os
import platform
from pathlib import Path

__all__ = ["machine_info"]


def machine_info() -> dict[str, object]:
    """CPU model, core count and platform string of this machine."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform()}
