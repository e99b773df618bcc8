"""``python -m mjrotor AIRFRAME`` is ``python -m mjrotor.run AIRFRAME``."""

import sys

from .cli.run import main

sys.exit(main())
