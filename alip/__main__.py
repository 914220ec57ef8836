"""Entry point of ``python -m alip``."""

import sys

from alip.cli import main

sys.exit(main())
