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
        signals.acknowledge()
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


SWALLOWED = """
import os, signal, sys, time
from skyloop import signals
signals.install(redeliver=True)
t0 = time.monotonic()
try:
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)
    except:                     # what a library's bare except does to a Ctrl-C (pymavlink's import)
        print("swallowed", flush=True)
    time.sleep(5.0)             # the command goes on as if nothing happened...
    print("NOT INTERRUPTED", flush=True)
except KeyboardInterrupt:
    signals.acknowledge()
    print(f"interrupted again after {time.monotonic() - t0:.2f} s", flush=True)
time.sleep(1.5)                 # acknowledged: no more deliveries
print("ended quietly", flush=True)
"""


def test_an_interrupt_a_library_swallows_comes_again_until_acknowledged():
    out = subprocess.run([sys.executable, "-c", SWALLOWED], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split("\n")
    assert lines[0] == "swallowed" and lines[1].startswith("interrupted again after ")
    assert float(lines[1].split()[-2]) < 2.0 and "NOT INTERRUPTED" not in out.stdout
    assert lines[2] == "ended quietly"
