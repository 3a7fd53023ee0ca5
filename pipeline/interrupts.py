"""Ctrl-C and SIGTERM: one exception, one line, nothing half written; worker pools that stop.

The command line runs inside :func:`signals_as_interrupts`: the first SIGINT or SIGTERM raises
:class:`Interrupted` (a :class:`KeyboardInterrupt`) in the main thread, the code under it cleans
up on the way out (staging folders, worker pools), and ``gustpipe`` prints one line and exits
with 128 + the signal number (130 for SIGINT, 143 for SIGTERM). A second signal during that
cleanup is ignored so the cleanup finishes; a third ends the process at once.

:func:`deferred_signals` holds signals back over a few lines that must not be cut (the renames
that put an output folder in place). :func:`worker_pool` / :func:`stop_pool` are the process
pools of studies and sweeps: workers ignore Ctrl-C (the parent decides), and on SIGTERM from
the parent a worker unwinds its running case (removing its staging folders) and exits.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import importlib
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Iterator

#: The signals that stop a command.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """A command stopped by a signal.

    Parameters
    ----------
    signum : int
        The signal (``signal.SIGINT`` or ``signal.SIGTERM``).
    detail : str, optional
        What was kept or discarded, for the one line the command prints.
    """

    def __init__(self, signum: int = signal.SIGINT, detail: str | None = None):
        super().__init__(signum)
        self.signum = int(signum)
        self.detail = detail

    @property
    def exit_code(self) -> int:
        """128 + the signal number (130 for SIGINT, 143 for SIGTERM)."""
        return 128 + self.signum

    @property
    def signal_name(self) -> str:
        """``"SIGINT"``, ``"SIGTERM"``."""
        return signal.Signals(self.signum).name


def as_interrupted(exc: BaseException) -> Interrupted:
    """An :class:`Interrupted` for any ``KeyboardInterrupt`` (a plain one is a SIGINT).

    Parameters
    ----------
    exc : BaseException
        The caught interrupt.
    """
    return exc if isinstance(exc, Interrupted) else Interrupted(signal.SIGINT)


# The signals received by each active signals_as_interrupts, innermost last (signal handling is
# the process's: this is its state, not a configuration).
_RECEIVED: list[list[int]] = []


def pending_interrupt() -> Interrupted | None:
    """The interrupt a signal raised inside :func:`signals_as_interrupts`, or None.

    Library code may turn the :class:`Interrupted` it receives into another error (a C
    extension interrupted while it initialises fails its import with ``ImportError``) or
    swallow it (``except ImportError`` around an optional import); the signal was still asked
    for, and this says so.
    """
    if _RECEIVED and _RECEIVED[-1]:
        return Interrupted(_RECEIVED[-1][0])
    return None


def raise_if_interrupted() -> None:
    """Raise the pending interrupt again, if a signal was received and its exception lost.

    Called where work starts (each stage of a run) and before an output folder is put in place,
    so that an interrupt swallowed by library code stops the command at the next such point.
    Outside :func:`signals_as_interrupts` this does nothing.
    """
    interrupt = pending_interrupt()
    if interrupt is not None:
        raise interrupt


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _restore(previous: dict) -> None:
    for signum, handler in previous.items():
        signal.signal(signum, handler if handler is not None else signal.SIG_DFL)


@contextlib.contextmanager
def signals_as_interrupts() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Interrupted` in the main thread while inside.

    Only the first signal raises; a second is ignored (the code under it is cleaning up), a
    third exits the process at once with 128 + its number. Outside the main thread this does
    nothing (Python delivers signals to the main thread only).
    """
    if not _in_main_thread():
        yield
        return
    received: list[int] = []

    def handler(signum, frame):
        received.append(signum)
        if len(received) == 1:
            raise Interrupted(signum)
        if len(received) >= 3:
            os._exit(128 + signum)

    previous = {signum: signal.getsignal(signum) for signum in STOP_SIGNALS}
    _RECEIVED.append(received)
    for signum in STOP_SIGNALS:
        signal.signal(signum, handler)
    try:
        yield
    finally:
        _restore(previous)
        _RECEIVED.remove(received)


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back until the block has run, then deliver them.

    For work that must finish once started: the renames that put an output folder in place, a
    study's report files. A third signal while held ends the process at once. Outside the main
    thread this does nothing.
    """
    if not _in_main_thread():
        yield
        return
    held: list[int] = []

    def hold(signum, frame):
        held.append(signum)
        if len(held) >= 3:  # asked three times: stop now
            os._exit(128 + signum)

    previous = {signum: signal.signal(signum, hold) for signum in STOP_SIGNALS}
    try:
        yield
    finally:
        _restore(previous)
        for signum in dict.fromkeys(held):
            signal.raise_signal(signum)


# -- worker pools ----------------------------------------------------------------------------------
class _WorkerStopped(BaseException):
    """Raised in a worker's running call when the parent stops the pool."""


_running_call = False


def _stop_worker(signum, frame) -> None:
    if _running_call:
        raise _WorkerStopped()  # unwind the call: its finally blocks remove staging folders
    os._exit(128 + signum)


def _init_worker(preload: tuple[str, ...] = ()) -> None:
    # Ctrl-C reaches the whole process group: the parent decides, workers carry on
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _stop_worker)
    for name in preload:  # loaded already in a forked worker; a spawned one imports them now
        importlib.import_module(name)


def run_in_worker(function, *args):
    """Call ``function(*args)`` in a :func:`worker_pool` worker, stoppable by :func:`stop_pool`.

    Submit this, with the function as its first argument, instead of the function itself.

    Parameters
    ----------
    function : callable
        A module-level function (it is pickled by reference).
    args : tuple
        Its positional arguments.
    """
    global _running_call
    _running_call = True
    try:
        return function(*args)
    except _WorkerStopped:
        os._exit(128 + signal.SIGTERM)
    finally:
        _running_call = False


def pool_context() -> multiprocessing.context.BaseContext:
    """Start method of local workers: ``fork`` on Linux, the platform default elsewhere.

    Forked workers inherit the imported pipeline (a spawned one spends ≈ 1.5 s importing it);
    :class:`~concurrent.futures.ProcessPoolExecutor` forks them at the first submit, before it
    starts any thread. macOS and Windows use ``spawn``.
    """
    if sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context()


def worker_pool(
    workers: int, preload: tuple[str, ...] = ()
) -> concurrent.futures.ProcessPoolExecutor:
    """A local process pool whose workers ignore Ctrl-C and stop cleanly on :func:`stop_pool`.

    Parameters
    ----------
    workers : int
        Worker processes, >= 1 [-].
    preload : tuple of str
        Modules the calls need, imported here once before the workers start: forked workers
        inherit them, spawned ones import them in their initializer, so no case pays for them
        (e.g. :data:`pipeline.experiments.gust.RUN_MODULES`) [-].
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    for name in preload:
        importlib.import_module(name)
    return concurrent.futures.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=pool_context(),
        initializer=_init_worker,
        initargs=(tuple(preload),),
    )


def stop_pool(executor: concurrent.futures.ProcessPoolExecutor, timeout_s: float = 10.0) -> None:
    """Cancel the queued calls and stop the workers now.

    Running calls (submitted through :func:`run_in_worker`) unwind — their staging folders are
    removed — and their futures fail; a worker still alive after ``timeout_s`` is killed.

    Parameters
    ----------
    executor : concurrent.futures.ProcessPoolExecutor
        A pool from :func:`worker_pool`.
    timeout_s : float
        Grace time of the workers [s].
    """
    # ProcessPoolExecutor has no public handle on its workers before Python 3.14
    processes = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout_s)
        if process.is_alive():
            process.kill()
            process.join()
    executor.shutdown(wait=True)
