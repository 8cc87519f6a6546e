"""``python -m freecad_blendspline``: see :mod:`freecad_blendspline.cli`."""

import sys

from .cli import main

sys.exit(main())
