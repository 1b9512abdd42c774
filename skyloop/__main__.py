"""``python -m skyloop``: the same command line as the ``skyloop`` script."""
import sys

try:
    from skyloop.cli import main
except KeyboardInterrupt:           # Ctrl-C before main() installs its handlers
    sys.exit(130)

sys.exit(main())
