"""Entry point for ``agents.pd.main`` (``--plain``: the plain pairing's residual; ``--grid``: the gain grid; avoids runpy's double-import warning of ``python -m agents.pd``)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from agents.pd import main  # noqa: E402

if __name__ == "__main__":
    main(argv=sys.argv[1:])
