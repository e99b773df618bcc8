"""``python -m mjrotor.analyze``: the same as ``mjrotor analyze`` (:mod:`mjrotor.cli.analyze`)."""

import sys

from .cli.analyze import main

if __name__ == "__main__":
    sys.exit(main())
