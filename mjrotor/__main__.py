"""``python -m mjrotor AIRFRAME`` is ``python -m mjrotor.run AIRFRAME``; ``python -m mjrotor COMMAND
…`` (``export px4 h6``, ``sweep SPEC.yaml``, ``--help``, ``--version``) is the ``mjrotor`` command."""

import sys

from .cli.main import COMMANDS

_first = sys.argv[1] if len(sys.argv) > 1 else None
if _first in {c.name for c in COMMANDS} | {"--version"}:
    from .cli.main import main
else:
    from .cli.run import main

sys.exit(main())
