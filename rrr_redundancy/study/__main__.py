"""``python -m rrr_redundancy.study``: the same as ``rrr-study``."""

import sys

from .cli import main

sys.exit(main())
