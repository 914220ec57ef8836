"""``python -m twin.montecarlo`` (see :mod:`twin.montecarlo.cli`)."""

import sys

from twin.montecarlo.cli import main

sys.exit(main())
