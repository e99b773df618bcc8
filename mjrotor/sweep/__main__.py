"""``python -m mjrotor.sweep``: see :mod:`mjrotor.cli.sweep`."""

import sys

from ..cli.sweep import main

if __name__ == "__main__":
    sys.exit(main())
