"""``python -m mjrotor AIRFRAME`` is ``python -m mjrotor.run AIRFRAME``."""

import sys

from .run import main

sys.exit(main())
