"""``python -m mjrotor.mjcf``: the same as ``mjrotor mjcf`` (:mod:`mjrotor.cli.mjcf`)."""

import sys

from .cli.mjcf import main

if __name__ == "__main__":
    sys.exit(main())
