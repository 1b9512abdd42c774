"""Signals that end a command: Ctrl-C and friends work from the first instruction to
the last, and never cut a flight log's finalisation short.

:func:`install` (the first thing :func:`skyloop.cli.main` does, before the slow imports
and argument parsing) makes SIGINT raise ``KeyboardInterrupt`` and SIGTERM, SIGQUIT and
SIGHUP raise ``SystemExit(128 + N)``, so ``with``/``finally`` blocks run and the exit
status is the shell's ``128 + N`` (130 for Ctrl-C).  It does so even when the process
was started with SIGINT and SIGQUIT ignored: a POSIX shell starts every background job
of a script (``skyloop run &`` without job control) that way, and Python keeps an
inherited SIG_IGN -- ``kill -INT`` and ``kill -QUIT`` then did nothing.  An ignored
SIGHUP is left ignored (that is what ``nohup`` asks for).

An interrupt raised where a library swallows it (a bare ``except:`` around an import in
pymavlink, for one) would be lost; so with ``install(redeliver=True)`` (the command line)
the signal is delivered again every ``REDELIVER_S`` until the command says it has been
handled (:func:`acknowledge`, which :func:`skyloop.cli.main` calls when the exception
reaches it); once acknowledged, a late delivery is ignored.

:func:`deferred` holds these signals over a short critical section (finalising a log,
forking the writer process): one that arrives meanwhile takes effect when it ends.
"""
from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading

NAMES = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM", signal.SIGQUIT: "SIGQUIT",
         signal.SIGHUP: "SIGHUP"}
ENDING = tuple(NAMES)
RESPECT_IGNORED = (signal.SIGHUP,)     # nohup: stay ignored
REDELIVER_S = 0.5                      # an unacknowledged interrupt comes again after this


def exit_status(signum: int) -> int:
    """The shell's exit status of a command ended by ``signum``: 128 + N."""
    return 128 + int(signum)


class _Handlers:
    """The installed handlers and whether their interrupt was handled."""

    def __init__(self, redeliver: bool) -> None:
        self.redeliver = redeliver
        self.pending: int | None = None
        self.acknowledged = threading.Event()

    def handle(self, signum: int, _frame) -> None:
        if self.acknowledged.is_set():
            return                             # the command is ending on the first one
        _quiet_unraisable()
        if self.pending is None:
            self.pending = signum
            if self.redeliver:
                threading.Thread(target=self._redeliver, name="skyloop-interrupt", daemon=True).start()
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise SystemExit(exit_status(signum))

    def _redeliver(self) -> None:
        while not self.acknowledged.wait(REDELIVER_S):
            os.kill(os.getpid(), self.pending)


def _quiet_unraisable() -> None:
    """After an interrupt, objects torn down half-built (an LLVM pass manager interrupted
    in numba's compiler) report "Exception ignored in __del__" tracebacks; they are the
    interrupt's echo, not errors, so they are dropped."""
    sys.unraisablehook = lambda _unraisable: None


def install(redeliver: bool = False) -> dict[int, object]:
    """Handlers for :data:`ENDING` as the module docstring says (main thread only; a
    no-op elsewhere, and where these handlers are already in place).  Returns the
    previous handlers, for :func:`restore`."""
    handlers = _Handlers(redeliver)
    saved: dict[int, object] = {}
    for sig in ENDING:
        try:
            old = signal.getsignal(sig)
            if (sig in RESPECT_IGNORED and old == signal.SIG_IGN) or isinstance(getattr(old, "__self__", None), _Handlers):
                continue
            saved[sig] = signal.signal(sig, handlers.handle)
        except (ValueError, OSError):          # not the main thread / not supported here
            pass
    return saved


def restore(saved: dict[int, object]) -> None:
    for sig, old in saved.items():
        signal.signal(sig, old)


def acknowledge() -> None:
    """The interrupt raised has been handled (the command is ending because of it): stop
    delivering it again.  Finds the handlers behind any :func:`deferred` in force."""
    for sig in ENDING:
        handler = signal.getsignal(sig)
        while handler is not None:
            owner = getattr(handler, "__self__", None)
            if isinstance(owner, _Handlers):
                owner.acknowledged.set()
                break
            handler = getattr(handler, "previous", None)


def interrupt_name(exc: BaseException) -> str:
    """'SIGINT', 'SIGTERM' ... for an exception :func:`install`'s handlers raised (or
    the exception's type name)."""
    if isinstance(exc, KeyboardInterrupt):
        return "SIGINT"
    if isinstance(exc, SystemExit) and isinstance(exc.code, int) and exc.code - 128 in NAMES:
        return NAMES[exc.code - 128]
    return type(exc).__name__


@contextlib.contextmanager
def deferred(signals: tuple[int, ...] = ENDING):
    """Hold ``signals`` while inside; the first one that arrived is delivered again on
    the way out, to the handler that was there before.  Main thread only (elsewhere, and
    for a signal that is ignored, nothing changes)."""
    arrived: list[int] = []
    saved: dict[int, object] = {}
    for sig in signals:
        try:
            previous = signal.getsignal(sig)
            if previous == signal.SIG_IGN:
                continue

            def hold(signum, _frame) -> None:
                arrived.append(signum)
            hold.previous = previous              # for acknowledge()
            saved[sig] = signal.signal(sig, hold)
        except (ValueError, OSError):
            pass
    try:
        yield
    finally:
        restore(saved)
        if arrived:
            signal.raise_signal(arrived[0])
