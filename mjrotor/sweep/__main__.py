"""``python -m mjrotor.sweep``: see :mod:`mjrotor.sweep.cli`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
