"""Entry point for ``agents.cost.main`` (avoids runpy's double-import warning of ``python -m agents.cost``)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from agents.cost import main  # noqa: E402

if __name__ == "__main__":
    main(sys.argv[1:])
