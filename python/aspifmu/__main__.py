"""``python -m aspifmu ...``: the command line of aspifmu.cli."""
import sys

from .cli import main

sys.exit(main())
