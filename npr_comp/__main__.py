"""``python -m npr_comp`` runs the ``npr-comp`` command line."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
