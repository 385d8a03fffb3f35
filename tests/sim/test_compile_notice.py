"""The "compiling" notice is about the step this run flies: said when that composition of the
loop's step is not in numba's cache, not when any other one is (issue 14: an SDRE flight
warned on every run until an FPRE flight had been flown once, or the other way round)."""

import logging
import uuid

from flightfaux import jit, scenarios
from flightfaux.apps.flight import fly
from flightfaux.sim import loop

NOTICE = "compiling the kernels of this run's step"


def short(controller):
    return scenarios.load("coordinated-turn").replace(
        flight={"duration_s": 3.0, "settle_s": 1.0}, maneuver={"start_s": 1.0},
        controller={"kind": controller})


def _notices(caplog):
    return [r for r in caplog.records if NOTICE in r.getMessage()]


def test_a_flight_whose_step_is_cached_says_nothing_and_one_whose_step_is_not_says_so(
        caplog, monkeypatch):
    fly(short("sdre"))  # compiled (and cached) now if it was not before
    answers = []
    real = loop.cached
    monkeypatch.setattr(loop, "cached", lambda fn: answers.append(real(fn)) or answers[-1])
    with caplog.at_level(logging.WARNING, logger="flightfaux.sim.loop"):
        fly(short("sdre"))
    assert answers == [True] and not _notices(caplog)
    # The same flight, its step taken for one not compiled yet: the notice, once.
    monkeypatch.setattr(loop, "cached", lambda fn: False)
    with caplog.at_level(logging.WARNING, logger="flightfaux.sim.loop"):
        fly(short("sdre"))
    assert len(_notices(caplog)) == 1


def test_cached_answers_for_one_composition_not_for_any(monkeypatch):
    fly(short("sdre"))
    assert jit.compiled_here(loop.step)  # the old check: some composition of step is cached
    # A composition never compiled (its own cache key) is not cached, whatever else is.
    other = jit.compose(loop.step, compiled=True, key=f"never-compiled-{uuid.uuid4().hex}",
                        OBSERVE=loop._observe, CHECK=loop._check, REFER=loop._refer,
                        DECIDE=loop._decide, APPLY=loop._apply, RECORD=loop._record)
    assert not loop.cached(other)
