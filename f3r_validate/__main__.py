"""``python -m f3r_validate``: the validation run (:func:`f3r_validate.run.main`)."""

import sys

from f3r_validate.run import main

sys.exit(main())
