"""``python -m ringnav``: the same command line as ``ringnav``."""

import sys

from ringnav.cli import main

sys.exit(main())
