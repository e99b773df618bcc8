"""``python -m mjrotor.run``: the same as ``mjrotor run`` (:mod:`mjrotor.cli.run`)."""

import sys

from .cli.run import main

if __name__ == "__main__":
    sys.exit(main())
