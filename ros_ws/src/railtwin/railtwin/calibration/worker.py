"""One background process that fits online calibration rounds while the caller goes on.

A round's fit (:func:`railtwin.calibration.online.fit_round`: the radius search and the
least-squares fit on everything so far) takes seconds of CPU. Run in a node's callback it holds
the node's executor that long: at 5x replay analysis_node fell behind its streams. Here it runs
in one worker process, started with ``spawn`` (a forked copy of a process that runs DDS threads
may inherit their locks held), niced below the caller so that the analysis keeps the CPU it
needs, and deaf to SIGINT (a Ctrl-C to the process group ends the node, which ends the worker;
the worker itself prints no traceback).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from multiprocessing.pool import AsyncResult

from railtwin.calibration.online import Round, RoundFit, fit_round
from railtwin.errors import RailtwinError

#: Niceness the worker adds to its own: the fits are background work.
NICE = 5


def _init_worker(nice: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.nice(nice)


class FitWorker:
    """Submit one round at a time; take its fit when done; close ends the worker."""

    def __init__(self, nice: int = NICE) -> None:
        self._pool = multiprocessing.get_context('spawn').Pool(1, initializer=_init_worker, initargs=(nice,))
        self._running: tuple[Round, AsyncResult[RoundFit | None]] | None = None

    @property
    def busy(self) -> bool:
        """True while a round is being fitted (or waits to be taken)."""
        return self._running is not None

    def submit(self, job: Round) -> None:
        """Start fitting a round (one at a time: check ``busy`` first)."""
        if self._running is not None:
            msg = 'calibration worker: a round is already being fitted'
            raise RailtwinError(msg)
        self._running = (job, self._pool.apply_async(fit_round, (job,)))

    def take(self) -> tuple[Round, RoundFit | None] | None:
        """The finished round and its fit, or None while it runs (or with nothing submitted).

        Raises:
            RailtwinError: The fit failed in the worker (the round is dropped; the worker stays).
        """
        if self._running is None or not self._running[1].ready():
            return None
        job, result = self._running
        self._running = None
        try:
            return job, result.get()
        except Exception as err:  # whatever the worker raised, as one line for the node's log
            msg = f'calibration round failed in the worker: {type(err).__name__}: {err}'
            raise RailtwinError(msg) from err

    def close(self) -> None:
        """End the worker now (a round being fitted is abandoned)."""
        self._pool.terminate()
        self._pool.join()
