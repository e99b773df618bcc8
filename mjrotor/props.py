"""``python -m mjrotor.props``: the same as ``mjrotor props`` (:mod:`mjrotor.cli.props`)."""

import sys

from .cli.props import main

if __name__ == "__main__":
    sys.exit(main())
