"""SIGTERM and SIGHUP end the command line the way Ctrl-C does: cleanly, nothing left behind.

Python turns SIGINT (Ctrl-C) into :class:`KeyboardInterrupt`, so every ``finally`` and
``except BaseException`` runs and removes its temporary files. SIGTERM (``kill``, systemd,
``timeout``) and SIGHUP (a closed terminal) would end the process on the spot instead,
leaving ``.NAME.spacearm-PID-XXXXXXXX.tmp`` files behind. :func:`termination_signals` makes
them raise :class:`Terminated`, a :class:`KeyboardInterrupt`, for the same clean-up; the
command line then exits with ``128 + signal number``, as a shell reports a killed process.
SIGINT gets the same handler, so that every interrupt is also noted: when a library swallows
the exception (:func:`pending_interrupt`), the command line still ends as interrupted, with
its outputs discarded.

SIGKILL cannot be caught: what it leaves is removed by the next write into the same folder
(:func:`spacearm_pin.atomic.remove_stale_temporaries`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

#: The signals turned into :class:`Terminated` (besides SIGINT, which Python already handles).
TERMINATION_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class Terminated(KeyboardInterrupt):
    """The process received a termination signal.

    Attributes:
        signum: the signal number (e.g. ``signal.SIGTERM``).
    """

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal_name(signum))


def signal_name(signum: int) -> str:
    """``SIGTERM`` for 15, and so on."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def interrupt_signal(exc: KeyboardInterrupt) -> int:
    """The signal behind an interrupt: the :class:`Terminated` signal, else SIGINT (Python's own Ctrl-C)."""
    return exc.signum if isinstance(exc, Terminated) else int(signal.SIGINT)


#: Signals received inside :func:`termination_signals` and not yet dealt with (see :func:`pending_interrupt`).
_received: list[int] = []
#: One entry per :func:`termination_signals` block being run (main thread): the process that runs it.
_inside: list[int] = []


def _end_if_forked(owner: int, signum: int) -> None:
    """In a process forked from ``owner`` before it set handlers of its own (a pool's worker): end at once.

    Exit status 128 + the signal, no traceback: the parent's handler would raise an interrupt in
    the child, or hold the signal where nothing would ever act on it (a pool's ``terminate()``
    would then wait for ever).
    """
    if os.getpid() != owner:
        os._exit(128 + signum)


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    if _inside:
        _end_if_forked(_inside[-1], signum)
    _received.append(signum)
    raise Terminated(signum)


def pending_interrupt() -> int | None:
    """The first signal received in :func:`termination_signals` and not forgotten, else ``None``.

    Some libraries swallow an interrupt raised inside them: trimesh catches ``BaseException``
    around its optional imports, pybind11 turns an exception raised while it converts
    arguments into a ``TypeError``. The signal is still noted here, so the command line can
    report an interrupt instead of going on or showing an unrelated error.
    """
    return _received[0] if _received else None


def forget_interrupts() -> None:
    """Forget the signals received so far (an interrupt that was handled, e.g. stopping ``view``)."""
    _received.clear()


def raise_if_interrupted() -> None:
    """Raise :class:`Terminated` for a signal that arrived but whose interrupt a library swallowed.

    Only inside :func:`termination_signals` (the command line): elsewhere a signal noted by an
    earlier block is stale, and a library call must not fail for it.
    """
    if _received and _inside:
        raise Terminated(_received[0])


def _swap_handlers(handler: Callable[[int, FrameType | None], None]) -> dict[signal.Signals, Any]:
    """Install ``handler`` for SIGINT, SIGTERM and SIGHUP, except where they are ignored.

    Returns:
        The handlers replaced, to give back to :func:`_restore_handlers`.
    """
    previous: dict[signal.Signals, Any] = {}
    for signum in (signal.SIGINT, *TERMINATION_SIGNALS):
        current = signal.getsignal(signum)
        if current is not signal.SIG_IGN and current is not None:
            previous[signum] = signal.signal(signum, handler)
    return previous


def _restore_handlers(previous: dict[signal.Signals, Any]) -> None:
    for signum, handler in previous.items():
        signal.signal(signum, handler)


@contextlib.contextmanager
def termination_signals() -> Iterator[None]:
    """Within this block SIGINT, SIGTERM and SIGHUP raise :class:`Terminated` (main thread only).

    A signal that was ignored when the block was entered (``nohup`` ignores SIGHUP, a shell
    ignores SIGINT for background jobs) stays ignored. Each signal is also noted
    (:func:`pending_interrupt`; cleared on entering). The previous handlers are restored on
    leaving, so the block can be used from tests that call the command line in-process. A
    process forked inside the block (a pool's worker) that gets a signal before it has set
    handlers of its own ends at once, exit status 128 + the signal, without a traceback.
    """
    forget_interrupts()
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = _swap_handlers(_raise_terminated)
    _inside.append(os.getpid())
    try:
        yield
    finally:
        _inside.pop()
        _restore_handlers(previous)


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP back until the block ends; then act on them as usual.

    For a short section that must not be cut in the middle, such as redirecting file
    descriptors 1 and 2 to capture what C code prints and restoring them: an interrupt in
    between would leave stderr pointing at a temporary file and lose the one-line message.
    Wrap the whole section (redirect, work, restore), not only its end. Main thread only
    (elsewhere it does nothing); the signals' own handlers are swapped for one that notes
    them, because masking them would not help while other threads (BLAS, OpenMP) run. A process
    forked inside the block (a pool's worker) that gets a signal before it has set handlers of its
    own ends at once, exit status 128 + the signal: nothing would ever act on a signal held there.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    owner = os.getpid()

    def hold(signum: int, frame: FrameType | None) -> None:
        _end_if_forked(owner, signum)
        held.append(signum)

    previous = _swap_handlers(hold)
    try:
        yield
    finally:
        _restore_handlers(previous)
        for number in dict.fromkeys(held):
            action = previous[signal.Signals(number)]
            if callable(action):
                action(number, None)  # raises Terminated or KeyboardInterrupt
            else:  # SIG_DFL: what the signal would have done
                os.kill(os.getpid(), number)
