"""``python -m skyloop``: the same command line as the ``skyloop`` script."""
import atexit
import os
import sys

try:
    from skyloop.cli import main
except KeyboardInterrupt:           # Ctrl-C before main() installs its handlers
    sys.exit(130)

INTERRUPTED = 130
status = main()
if status == INTERRUPTED:
    # Exit 130 as the script does.  Under ``python -m``, CPython (Py_RunMain) kills the
    # process with SIGINT at exit if a KeyboardInterrupt ever ended an exec()'d string --
    # dataclasses and namedtuples build their methods that way at import -- even one the
    # program caught and handled; so finish here: exit handlers, streams, then exit.
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)
sys.exit(status)
