"""skyloop.signals: handlers that work even when the process started with SIGINT ignored,
and a deferral that never loses the signal it held."""
import signal
import subprocess
import sys

import pytest

from skyloop import signals
from tests.paths import ROOT


def test_deferred_holds_a_signal_and_delivers_it_on_the_way_out():
    saved = signals.install()
    reached = []
    try:
        with pytest.raises(KeyboardInterrupt):
            with signals.deferred():
                signal.raise_signal(signal.SIGINT)
                reached.append("after the signal")          # not cut short
        with pytest.raises(SystemExit) as exc:
            with signals.deferred():
                signal.raise_signal(signal.SIGTERM)
                signal.raise_signal(signal.SIGINT)          # the first one held is the one delivered
        assert exc.value.code == 128 + signal.SIGTERM
    finally:
        signals.restore(saved)
    assert reached == ["after the signal"]


def test_interrupt_names_and_exit_status():
    assert signals.interrupt_name(KeyboardInterrupt()) == "SIGINT"
    assert signals.interrupt_name(SystemExit(128 + signal.SIGTERM)) == "SIGTERM"
    assert signals.interrupt_name(SystemExit(128 + signal.SIGQUIT)) == "SIGQUIT"
    assert signals.interrupt_name(ValueError()) == "ValueError"
    assert signals.exit_status(signal.SIGINT) == 130


CHILD = """
import signal, sys
from skyloop import signals
signals.install()
print(signal.getsignal(signal.SIGINT) is not signal.SIG_IGN,
      signal.getsignal(signal.SIGQUIT) is not signal.SIG_IGN,
      signal.getsignal(signal.SIGHUP) is signal.SIG_IGN)
"""


def test_install_takes_back_inherited_ignored_sigint_and_sigquit_but_not_nohup():
    """What a shell does to `cmd &` in a script (SIGINT and SIGQUIT ignored) and what
    nohup does (SIGHUP ignored), before the child runs."""
    def ignore():
        for sig in (signal.SIGINT, signal.SIGQUIT, signal.SIGHUP):
            signal.signal(sig, signal.SIG_IGN)

    out = subprocess.run([sys.executable, "-c", CHILD], cwd=ROOT, capture_output=True, text=True,
                         timeout=60, preexec_fn=ignore)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "True", "True"]
