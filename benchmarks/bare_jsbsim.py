#!/usr/bin/env python3
"""JSBSim alone: the project's aircraft stepped with the property I/O a controller needs, and nothing
else.  The baseline of every flight-loop speed figure (benchmarks/speed.py runs it side by side).

    python benchmarks/bare_jsbsim.py [STEPS]    -> prints the wall seconds of the stepping loop

Per step: 15 property reads (body velocities and rates, Euler angles, altitude, alpha, beta,
true airspeed, latitude, longitude) through property nodes looked up once, 4 writes of
constant commands, and ``FGFDMExec.run()``; set-up and trim are not timed.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("JSBSIM_DEBUG", "0")
import jsbsim  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]  # holds aircraft/tactical_uav/tactical_uav.xml
FT_M = 0.3048
READS = ("velocities/u-fps", "velocities/v-fps", "velocities/w-fps", "velocities/p-rad_sec",
         "velocities/q-rad_sec", "velocities/r-rad_sec", "attitude/phi-rad", "attitude/theta-rad",
         "attitude/psi-rad", "position/h-sl-meters", "aero/alpha-rad", "aero/beta-rad",
         "velocities/vt-fps", "position/lat-geod-deg", "position/long-gc-deg")
WRITES = ("fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm", "fcs/rudder-cmd-norm",
          "fcs/throttle-cmd-norm")


def stepping_s(steps: int) -> float:
    """Wall seconds of ``steps`` controller-shaped steps of the trimmed UAV at 120 Hz."""
    fdm = jsbsim.FGFDMExec(str(ROOT))
    fdm.set_debug_level(0)
    fdm.disable_output()
    if not fdm.load_model("tactical_uav"):
        raise SystemExit(f"could not load aircraft/tactical_uav from {ROOT}")
    fdm.set_dt(1.0 / 120.0)
    fdm["ic/h-sl-ft"] = 1000.0 / FT_M
    fdm["ic/vt-fps"] = 40.0 / FT_M
    fdm.run_ic()
    fdm["simulation/do_simple_trim"] = 1
    pm = fdm.get_property_manager()
    reads = [pm.get_node(name, False) for name in READS]
    writes = [pm.get_node(name, True) for name in WRITES]
    values = [node.get_double_value() for node in writes]
    run = fdm.run
    t0 = time.perf_counter()
    for _ in range(steps):
        [node.get_double_value() for node in reads]
        for node, value in zip(writes, values):
            node.set_double_value(value)
        run()
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"{stepping_s(int(sys.argv[1]) if len(sys.argv) > 1 else 12000):.4f}")
