"""``python -m sbo.montecarlo``: fly an i-load set through Monte Carlo dispersions.

The command of the landing application's Monte Carlo; see :mod:`sbo.landing.montecarlo.cli`.
"""

import sys

from sbo.landing.montecarlo.cli import main

if __name__ == "__main__":
    sys.exit(main())
