"""``python -m freecover_cpp``: the command line (see freecover_cpp.cli)."""

import sys

from .cli import main

sys.exit(main())
