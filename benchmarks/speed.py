#!/usr/bin/env python3
"""The flight loop's speed against JSBSim alone, measured side by side on this machine.

    python benchmarks/speed.py [--repeats 5] [--quick] [--profile]

Per pass, interleaved (A B C ... A B C ...), and reported as medians:

1. JSBSim alone (benchmarks/bare_jsbsim.py): the trimmed UAV stepped for the steps of 100 s
   with the 15 property reads and 4 writes a controller needs, nothing else.
2. The marginal wall time of a flight, as ``flightfaux fly coordinated-turn --no-figures``
   flies it (telemetry.csv and summary.json written): a 120 s flight minus a 20 s one, so
   that start-up, trim and the command table cancel; for
   - the loop with an autopilot that does nothing (the steady turn's trim inputs, open
     loop, through the same compiled step): the loop's own cost, with the files and
     without them (what telemetry.csv costs, by difference),
   - SDRE with gains every step, SDRE at the thesis's 2 Hz, and FPRE.
   Each ratio to (1); targets: the loop <= 1.5x, SDRE <= 5x, FPRE <= 3x.
3. With --profile, where a step's time goes: the compiled step's own time a call in a
   120 s flight under cProfile (the floor's, SDRE's, FPRE's), the same step timed alone on
   a frozen state (no JSBSim; Newton starts from the answer), and cProfile's top entries.

The machine is shared and noisy: read the ratios, taken pass by pass, not the absolute times.
--quick flies 40 s - 20 s with one pass, for a smoke test.
"""

from __future__ import annotations

import argparse
import cProfile
import datetime
import io
import os
import platform
import pstats
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as flightfaux runs

import jsbsim  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bare_jsbsim  # noqa: E402

from flightfaux import scenarios  # noqa: E402
from flightfaux.apps.flight import fly_setup  # noqa: E402
from flightfaux.autopilot import dual_loop  # noqa: E402
from flightfaux.jit import kernel  # noqa: E402
from flightfaux.scenarios.build import build  # noqa: E402
from flightfaux.sim.loop import compiled_step  # noqa: E402

SCENARIO = "coordinated-turn"
SHORT_S = 20.0  # the turn starts at 10 s; the metrics' settle time is 30 s (none in 20 s)
CASES = (  # label, controller, gain_update_hz, target ratio to JSBSim alone
    ("SDRE, gains every step", "sdre", 120.0, 5.0),
    ("SDRE, gains at 2 Hz (thesis)", "sdre", 2.0, None),
    ("FPRE", "fpre", 120.0, 3.0))
FLOOR = ("the loop, autopilot doing nothing", 1.5)
BARE_LOOP = "the loop, autopilot doing nothing, no files"  # what telemetry.csv costs, by difference


class Idle(NamedTuple):
    diag: np.ndarray


@kernel
def _feed_forward(s, k, t, y, r, d):
    """The steady turn's trim inputs, open loop: the autopilot's feed-forward and nothing else."""
    return r[dual_loop.INNER_FF:dual_loop.AIRSPEED].copy(), 0


class FeedForward:
    """A policy that costs nothing: what the loop costs around an autopilot."""

    def __init__(self, names):
        self.diagnostic_names = tuple(names)
        self.state = Idle(np.zeros(len(names)))
        self.failures = 0

    def kernels(self):
        return _feed_forward, self.state

    def reset(self):
        pass

    def diagnostics(self):
        return dict(zip(self.diagnostic_names, self.state.diag.tolist()))


def flight(kind: str, gain_update_hz: float, duration_s: float, idle: bool = False):
    """The coordinated turn built for ``kind`` (with the autopilot that does nothing if ``idle``)."""
    setup = build(scenarios.load(SCENARIO).replace(
        flight={"duration_s": duration_s},
        controller={"kind": kind, "gain_update_hz": gain_update_hz}))
    if idle:
        setup.policy = FeedForward(setup.policy.diagnostic_names)
    return setup


def flight_s(kind: str, hz: float, duration_s: float, idle: bool = False,
             files: bool = True) -> float:
    """Wall seconds of one whole flight, start-up included; telemetry.csv and summary.json
    written unless ``files`` is False."""
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        summary = fly_setup(flight(kind, hz, duration_s, idle), out if files else None)
        wall = time.perf_counter() - t0
    if not summary["completed"]:
        raise SystemExit(f"{kind} at {hz:g} Hz did not complete: {summary['failure']}; "
                         "the time of a failed flight means nothing")
    return wall


def marginal_s(kind: str, hz: float, long_s: float, idle: bool = False,
               files: bool = True) -> float:
    return (flight_s(kind, hz, long_s, idle, files)
            - flight_s(kind, hz, SHORT_S, idle, files))


def measure(repeats: int, long_s: float) -> dict:
    steps = int(round((long_s - SHORT_S) * 120))
    rows = {"JSBSim alone": [], BARE_LOOP: [], FLOOR[0]: [],
            **{label: [] for label, *_ in CASES}}
    for label, kind, hz, _ in CASES:  # compile or load the kernels before anything is timed
        flight_s(kind, hz, SHORT_S)
    flight_s("sdre", 120.0, SHORT_S, idle=True)
    for i in range(repeats):
        rows["JSBSim alone"].append(bare_jsbsim.stepping_s(steps))
        rows[BARE_LOOP].append(marginal_s("sdre", 120.0, long_s, idle=True, files=False))
        rows[FLOOR[0]].append(marginal_s("sdre", 120.0, long_s, idle=True))
        for label, kind, hz, _ in CASES:
            rows[label].append(marginal_s(kind, hz, long_s))
        print(f"  pass {i + 1}/{repeats}: "
              + ", ".join(f"{k} {1e6 * v[-1] / steps:.1f} us" for k, v in rows.items()),
              flush=True)
    base = np.array(rows["JSBSim alone"])
    print(f"\n### The flight loop against JSBSim alone: {steps} steps ({long_s:g} s - "
          f"{SHORT_S:g} s flights), {repeats} interleaved passes\n")
    print("| run | us a step (median) | ratio to JSBSim alone, median (min-max over passes) "
          "| target | verdict |")
    print("|---|---|---|---|---|")
    print(f"| JSBSim alone (15 reads, 4 writes, run) | {1e6 * np.median(base) / steps:.1f} | 1.00 "
          "| | |")
    targets = {BARE_LOOP: None, FLOOR[0]: FLOOR[1], **{label: t for label, _, _, t in CASES}}
    verdicts = {}
    for label, target in targets.items():
        r = np.array(rows[label]) / base  # pass by pass: each against the baseline beside it
        med = float(np.median(r))
        verdict = "" if target is None else (
            "PASS" if med <= target else f"FAIL, {med / target:.2f}x the target")
        verdicts[label] = med
        print(f"| marginal flight, {label} | {1e6 * np.median(rows[label]) / steps:.1f} "
              f"| {med:.2f} ({r.min():.2f}-{r.max():.2f}) "
              f"| {'' if target is None else f'<= {target:g}x'} | {verdict} |")
    return verdicts


def step_alone(kind: str, steps: int = 5000) -> float:
    """us a step of the compiled step with JSBSim's place taken by a frozen state."""
    setup = flight(kind, 120.0, SHORT_S)

    setup.policy.reset()
    fn, parts = compiled_step(setup.plant, setup.policy, setup.reference, setup.recorder)
    setup.plant.pull()
    for k in range(3):  # the first step solves the CAREs from scratch in Python
        status = fn(k, k / 120, parts)
        if status:
            setup.policy.resolve(status, 0.0)
    setup.recorder.take()
    t0 = time.perf_counter()
    for k in range(steps):
        fn(k % 500, (k % 500) / 120, parts)
        if k % 500 == 499:
            setup.recorder.take()
    return 1e6 * (time.perf_counter() - t0) / steps


def _profiled(kind: str, idle: bool) -> pstats.Stats:
    """cProfile of one 120 s flight (files written): the steady turn dominates, as in the figures."""
    prof = cProfile.Profile()
    with tempfile.TemporaryDirectory() as out:
        setup = flight(kind, 120.0, 120.0, idle)
        prof.enable()
        fly_setup(setup, out)
        prof.disable()
    return pstats.Stats(prof)


def _step_in_flight_us(stats: pstats.Stats) -> float:
    """Own time a call of the compiled step (one C call: cProfile adds nothing inside it)."""
    for (_, _, name), (_, calls, own, _, _) in stats.stats.items():
        if name.startswith("<built-in method flightfaux.sim.loop.step_"):
            return 1e6 * own / calls
    raise SystemExit("the compiled step is not in the profile: did the flight run compiled?")


def profile() -> None:
    print("\n### Where a step goes\n")
    empty = kernel(lambda k, t, parts: 0)
    empty(0, 0.0, None)
    t0 = time.perf_counter()
    for k in range(20000):
        empty(k, 0.0, None)
    call_us = 1e6 * (time.perf_counter() - t0) / 20000
    print(f"A call of an empty compiled function of the step's 3 arguments: {call_us:.2f} us.\n")
    print("| autopilot | the compiled step in a 120 s flight, us a call | "
          "the compiled step alone on a frozen state, us |")
    print("|---|---|---|")
    texts = {}
    for kind, label, idle in (("sdre", "none (the floor)", True), ("sdre", "SDRE", False),
                              ("fpre", "FPRE", False)):
        stats = _profiled(kind, idle)
        alone = "" if idle else f"{step_alone(kind):.1f}"
        print(f"| {label} | {_step_in_flight_us(stats):.1f} | {alone} |")
        if not idle:
            buf = io.StringIO()
            stats.stream = buf
            stats.strip_dirs().sort_stats("tottime").print_stats(12)
            texts[label] = buf.getvalue()
    for label, text in texts.items():
        print(f"\ncProfile of a 120 s {label} flight, top 12 by own time:\n```\n"
              f"{text[text.index('ncalls'):].rstrip()}\n```")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5, help="interleaved passes (default 5)")
    ap.add_argument("--quick", action="store_true", help="40 s - 20 s flights, one pass")
    ap.add_argument("--long", type=float, default=120.0, metavar="S",
                    help="the long flight of the difference, s (default 120; longer flights "
                         "shrink the start-up's scatter in the figures)")
    ap.add_argument("--profile", action="store_true", help="also show where a step's time goes")
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error("--repeats must be at least 1")
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, nproc "
          f"{len(os.sched_getaffinity(0))}, python {platform.python_version()}, numpy "
          f"{np.__version__}, numba {numba.__version__}, jsbsim {jsbsim.__version__}, "
          f"{datetime.date.today().isoformat()}, load average {os.getloadavg()[0]:.2f}")
    if not args.long > SHORT_S:
        ap.error(f"--long must exceed the {SHORT_S:g} s of the short flight")
    measure(1 if args.quick else args.repeats, 40.0 if args.quick else args.long)
    if args.profile:
        profile()


if __name__ == "__main__":
    main()
