"""Make the helper modules of this directory (faults, clirun) importable by tests and workers."""

import sys
from pathlib import Path

HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:
    sys.path.insert(0, HERE)
