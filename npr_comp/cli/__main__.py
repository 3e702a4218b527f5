"""``python -m npr_comp.cli``."""

import sys

from . import main

if __name__ == "__main__":
    sys.exit(main())
