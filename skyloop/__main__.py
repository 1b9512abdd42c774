"""``python -m skyloop``: the same command line as the ``skyloop`` script."""
import sys

from skyloop.cli import main

sys.exit(main())
