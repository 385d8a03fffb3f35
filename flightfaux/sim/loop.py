"""The one loop: a plant, a policy and a reference on integer ticks, the sinks fed in blocks.

Each step k (:func:`step`, the one definition of a step):

    y = OBSERVE(plant)                   measure
    status = CHECK(plant, y)             crash, departure, ...: the run ends here
    r, d = REFER(reference, k, t, y)     the command and the measured disturbance
    u, status = DECIDE(policy, k, t, y, r, d)
    u, status = APPLY(plant, u, d)       the input within the plant's limits
    RECORD(recorder, k, t, y, r, d, u, policy, plant)

then the plant advances (:meth:`Plant.push`).  :func:`run` binds the parts either to
compiled kernels (when the plant, policy, reference and recorder all have them: one
compiled call a step) or to their Python methods, and owns everything that ends a
run: a plant's status, a Riccati failure, Ctrl-C, SIGTERM and SIGHUP.  Whatever ends
it, the rows recorded so far reach the sinks, followed by the summary.

Statuses: 0 goes on; 1-99 are the plant's (:meth:`Plant.failure` says what they
mean); 100 and up are the policy's, which :meth:`resolve` either mends (the step is
then taken again) or raises on as RiccatiError.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from flightfaux.control.policy import POLICY_STATUS, Observation
from flightfaux.jit import SOURCE_HASH, compose, entry
from flightfaux.plants.base import OK, POINTS_LEFT, Plant
from flightfaux.riccati import RiccatiError
from flightfaux.sim import signals
from flightfaux.sim.parts import structure
from flightfaux.sim.sink import FileError, SinkSet

log = logging.getLogger(__name__)

BLOCK_STEPS = 600  # steps between hand-overs to the sinks (5 s of flight at 120 Hz)
LIVE_BLOCK_S = 0.1  # with a live command source: commands are taken every 0.1 s of flight


def step(k, t, parts):
    """One control step (see the module docstring); 0, or the status that stopped it."""
    y = OBSERVE(parts.plant)  # noqa: F821 - the parts are bound by compose
    status = CHECK(parts.plant, y)  # noqa: F821
    if status != OK:
        return status
    r, d = REFER(parts.reference, k, t, y)  # noqa: F821
    u, status = DECIDE(parts.policy, k, t, y, r, d)  # noqa: F821
    if status != OK:
        return status
    u, status = APPLY(parts.plant, u, d)  # noqa: F821
    if status != OK:
        return status
    RECORD(parts.recorder, k, t, y, r, d, u, parts.policy, parts.plant)  # noqa: F821
    return OK


class Parts(NamedTuple):
    plant: object
    reference: object
    policy: object
    recorder: object


# ---- the parts as Python calls ------------------------------------------------------------

def _observe(plant):
    return plant.observe()


def _check(plant, y):
    return plant.check(y)


def _refer(reference, k, t, y):
    return reference(k, t, y.y)  # the measurement, as the compiled step hands it on


def _decide(policy, k, t, y, r, d):
    return np.atleast_1d(policy(Observation(k, t, y.y, y.x, r, d))), OK


def _apply(plant, u, d):
    return plant.apply(u, d)


def _record(recorder, k, t, y, r, d, u, policy, plant):
    recorder.record(k, t, y, r, d, u, policy, plant)


PLAIN = compose(step, compiled=False, OBSERVE=_observe, CHECK=_check, REFER=_refer,
                DECIDE=_decide, APPLY=_apply, RECORD=_record)


def compiled_step(plant: Plant, policy, reference, recorder):
    """The compiled step and its parts' states, or None where a part has no compiled form."""
    kernels = [getattr(p, "kernels", lambda: None)() for p in (plant, policy, reference, recorder)]
    if any(k is None for k in kernels):
        return None
    (observe, check, apply, plant_state), (decide, policy_state), (refer, reference_state), \
        (record, recorder_state) = kernels
    fn = compose(step, compiled=True, OBSERVE=observe, CHECK=check, REFER=refer, DECIDE=decide,
                 APPLY=apply, RECORD=record)
    parts = structure(Parts(plant_state, reference_state, policy_state, recorder_state))
    if not cached(fn):
        log.warning("flightfaux: compiling the kernels of this run's step: the first run of "
                    "each controller on this machine takes about a minute longer")
    return entry(fn, 0, 0.0, parts), parts


def cached(fn) -> bool:
    """Whether numba's cache holds the compiled step ``fn`` (a composition of :func:`step`)
    for these sources: its index file, which numba writes once it has compiled it."""
    py = getattr(fn, "py_func", fn)
    folder = Path(py.__code__.co_filename).parent / "__pycache__" / f"numba-{SOURCE_HASH}"
    return any(folder.glob(f"{Path(py.__code__.co_filename).stem}.{py.__qualname__}-*.nbi"))


@dataclass
class Result:
    """How a run ended: if it stopped early, at which step and why; its wall time.

    ``cause`` is "plant" (a status of the plant's: crash, departure, divergence),
    "riccati" (a RiccatiError), "signal" (Ctrl-C, SIGTERM, SIGHUP) or "write" (a file of
    the run could not be written: :class:`~flightfaux.sim.sink.FileError`); ``reason`` is
    the plant's, the solver's, the signal's or the file's own words.
    """

    stopped_at: int | None = None
    cause: str | None = None
    reason: str | None = None
    wall_s: float = 0.0

    @property
    def completed(self) -> bool:
        return self.cause is None


def run(plant: Plant, policy, reference, recorder, *, steps: int, sinks: SinkSet | None = None,
        meta: dict | None = None, monitor=None, every: int = 1,
        summarise: Callable[[Result], dict] | None = None, compiled: bool | None = None,
        batch_raises: bool = False, commands=None) -> Result:
    """Run ``steps`` control steps; hand the recorded rows to ``sinks`` as they are flown.

    ``recorder.take()`` gives each block's first step and rows (control rate, time in
    column 0) or None; ``monitor.block(k0, rows)`` (if given) sees them all and returns events
    ``(t_s, text, level)``, and ``monitor.end(result)`` those of the end; the sinks get
    every ``every``-th step's row and the events.
    ``summarise(result)`` makes the summary the sinks are closed with.  ``compiled``:
    None uses the compiled step where every part has one, False never does.
    ``batch_raises``: a RiccatiError (which names no point of a batch) propagates.
    ``commands``: a source of commands taken between steps (from step 1 on: step 0 is the
    scenario's), :class:`flightfaux.scenarios.commands.Commander`'s ``due(k)``,
    ``next_step(k)``, ``apply(k, command)`` and ``live``; a live one is asked every
    LIVE_BLOCK_S of flight (12 steps at 120 Hz), a log's at each of its steps.
    """
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    sinks = sinks if sinks is not None else SinkSet([])
    policy.reset()
    fused = None if compiled is False else compiled_step(plant, policy, reference, recorder)
    if compiled and fused is None:
        raise ValueError("compiled=True, but a part has no compiled form")
    fn, parts = fused if fused is not None else (PLAIN, Parts(plant, reference, policy, recorder))
    result = Result()
    wall0 = time.perf_counter()
    k = 0

    def stop(cause: str, reason: str) -> None:
        # The rows recorded are the steps taken, whatever ended the run.
        result.cause, result.reason, result.stopped_at = cause, reason, recorder.count
        if cause != "plant":
            plant.stop(recorder.count, reason)

    # The handlers stay in place to the end: a signal while the run writes its end waits
    # for the files to be whole (and is raised then as Stopped), it never kills the
    # process between two files.
    with signals.as_exceptions():
        try:
            sinks.open(meta or {})
            block = (min(BLOCK_STEPS, max(1, round(LIVE_BLOCK_S / plant.dt_s)))
                     if getattr(commands, "live", False) else BLOCK_STEPS)
            while k < steps:
                end = min(steps, k + block)
                if commands is not None and k > 0:
                    for command in commands.due(k):
                        event = (k * plant.dt_s, commands.apply(k, command), "info")
                        sinks.event(*(monitor.emit([event])[0] if monitor is not None else event))
                nxt = commands.next_step(k) if commands is not None else None
                if nxt is not None and nxt > k:
                    end = min(end, nxt)
                k, status = plant.run_block(fn, parts, k, end)
                if status == POINTS_LEFT:
                    policy.select(plant.take_kept())  # the recorder keeps every point's rows
                elif status >= POLICY_STATUS:
                    policy.resolve(status, k * plant.dt_s)  # raises where it cannot mend
                elif status != OK:
                    stop("plant", plant.failure(status))
                    break
                with signals.deferred():  # a signal waits until every sink has the block
                    _hand_over(recorder, monitor, sinks, every)
        except RiccatiError as exc:
            if batch_raises:
                raise
            stop("riccati", str(exc))
        except FileError as exc:  # a file of the run cannot be written: nothing to fly for
            stop("write", str(exc))
        except signals.Stopped as exc:
            stop("signal", exc.reason)
        except SystemError as exc:
            if not signals.interrupt_in(exc):
                raise
            stop("signal", "interrupted")
        finally:
            with signals.deferred():
                try:
                    _hand_over(recorder, monitor, sinks, every)
                except FileError as exc:  # the rows after the last hand-over; the file holds
                    if result.cause is None:  # those before
                        stop("write", str(exc))
                result.wall_s = time.perf_counter() - wall0
                for event in (monitor.end(result) if monitor is not None else ()):
                    _event(sinks, event)
                sinks.close(summarise(result) if summarise is not None else {})
    return result


def _event(sinks: SinkSet, event) -> None:
    try:
        sinks.event(*event)
    except FileError:  # kept in sinks.file_errors; the end goes on to every other sink
        pass


def _hand_over(recorder, monitor, sinks: SinkSet, every: int) -> None:
    block = recorder.take()
    if block is None:
        return
    k0, rows = block
    for event in (monitor.block(k0, rows) if monitor is not None else ()):
        sinks.event(*event)
    sel = rows[(np.arange(k0, k0 + len(rows)) % every) == 0]
    if len(sel):
        sinks.samples(sel[:, 0], sel)
