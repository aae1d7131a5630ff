"""``python -m lift_drake``: the lift-drake command line."""

import sys

from lift_drake.cli import main

sys.exit(main())
