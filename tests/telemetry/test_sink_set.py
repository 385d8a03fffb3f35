"""SinkSet: several runs, then finish() once; a sink that fails is reported, released and dropped."""

from __future__ import annotations

import logging

import numpy as np

from flightfaux.sim.sink import Sink, SinkSet

META = {"columns": ("t_s", "h_m")}


class Calls(Sink):
    """Notes every call it gets; ``fails_in`` names the one that raises."""

    def __init__(self, fails_in: str | None = None):
        self.calls, self.fails_in = [], fails_in

    def _note(self, name: str) -> None:
        self.calls.append(name)
        if name == self.fails_in:
            raise OSError(f"{name} broke")

    def open(self, meta):
        super().open(meta)
        self._note("open")

    def samples(self, t_s, rows):
        self._note("samples")

    def close(self, summary):
        self._note("close")

    def finish(self):
        self._note("finish")


def two_runs(fan: SinkSet) -> None:
    for _ in range(2):
        fan.open(META)
        fan.samples(np.zeros(1), np.zeros((1, 2)))
        fan.close({})
    fan.finish()


def test_finish_comes_once_after_the_last_run():
    sinks = [Calls(), Calls()]
    two_runs(SinkSet(sinks))
    for sink in sinks:
        assert sink.calls == ["open", "samples", "close"] * 2 + ["finish"]


def test_a_sink_failing_in_finish_is_reported_and_the_others_still_finish(caplog):
    broken, fine = Calls(fails_in="finish"), Calls()
    fan = SinkSet([broken, fine])
    with caplog.at_level(logging.ERROR, logger="flightfaux.sim.sink"):
        two_runs(fan)
    assert fine.calls[-1] == "finish" and broken.calls.count("finish") == 1
    assert fan.sinks == [fine]
    assert [r.getMessage() for r in caplog.records] == [
        "flightfaux: Calls.finish failed (finish broke); continuing without it"]


def test_a_sink_dropped_mid_run_is_closed_and_finished_once():
    broken, fine = Calls(fails_in="samples"), Calls()
    two_runs(SinkSet([broken, fine]))
    assert broken.calls == ["open", "samples", "close", "finish"]  # released, then no more calls
    assert fine.calls == ["open", "samples", "close"] * 2 + ["finish"]
