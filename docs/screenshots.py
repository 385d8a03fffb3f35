#!/usr/bin/env python3
"""Draw flightfaux's Rerun recordings in the real viewer, headless, for the docs and for CI.

    python docs/screenshots.py           # fly, compare and run an example; docs/img/*.png
    python docs/screenshots.py --check   # one frame of a flight: are its 3D view, map and plots drawn?

Each recording is made by the command a user would type (``flightfaux fly ... --rerun``,
``flightfaux compare``, ``flightfaux example ... --rerun``), then opened in a headless viewer
on the software Vulkan driver and captured in its default blueprint at a chosen time.

``--check`` flies 60 s of the coordinated turn and captures each shown 3D view, map and
time-series plot at t = 45 s on its own; it fails (exit 1) when one of them holds fewer than
MIN_DRAWN_PX coloured pixels, or when a kind of view is missing, and says which.  Without
the driver it says in one line what to install (exit 2).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from flightfaux.telemetry import rerun_render  # noqa: E402

IMG = ROOT / "docs" / "img"
CHECKED = ("3D", "Map", "TimeSeries")
# A drawn series, track or marker is hundreds of coloured pixels; an empty view is none.  50
# leaves room for a short series in a small view (a heading ramp in a third of a row: ~90).
MIN_DRAWN_PX = 50


def flightfaux(*args: str) -> None:
    """One flightfaux command, as a user runs it; its output goes to ours."""
    subprocess.run([sys.executable, "-m", "flightfaux", *args], cwd=ROOT, check=True)


def check(work: Path) -> int:
    rrd = work / "flight.rrd"
    flightfaux("fly", "coordinated-turn", "--duration", "60", "--no-figures",
               "--out", str(work / "flight"), "--rerun", str(rrd))
    with rerun_render.headless_viewer() as viewer:
        rerun_render.show(viewer, rrd, 45.0)
        shots = rerun_render.screenshot_views(viewer, work / "views", CHECKED)
    failed = [f"{name}: {px} coloured pixels" for name, (_, px) in shots.items() if px < MIN_DRAWN_PX]
    missing = [c for c in CHECKED if not any(name.startswith(c + ":") for name in shots)]
    for name, (_, px) in shots.items():
        print(f"  {name:<32} {px:>7} coloured pixels")
    if failed or missing:
        print("render check failed: " + "; ".join(
            [*failed, *(f"no {c} view drawn" for c in missing)]), file=sys.stderr)
        return 1
    print(f"render check passed: {len(shots)} views drawn at t = 45 s")
    return 0


def _shrink(png: Path) -> None:
    """The same picture in 256 colours: a quarter of the bytes, and the viewer's flat colours
    and thin lines survive it."""
    from PIL import Image

    with Image.open(png) as image:
        small = image.convert("RGB").quantize(256)
    small.save(png, optimize=True)


def screenshots(work: Path) -> None:
    IMG.mkdir(parents=True, exist_ok=True)
    runs = {}
    for controller in ("sdre", "fpre"):
        runs[controller] = work / f"turn-{controller}"
        flightfaux("fly", "coordinated-turn-turbulent", "--controller", controller, "--no-figures",
                   "--out", str(runs[controller]), "--rerun", str(work / f"turn-{controller}.rrd"))
    flightfaux("fly", "racetrack", "--no-figures", "--out", str(work / "racetrack"),
               "--rerun", str(work / "racetrack.rrd"))
    flightfaux("compare", str(runs["sdre"]), str(runs["fpre"]), "--out", str(work / "compare"),
               "--rerun", str(work / "compare.rrd"))
    flightfaux("example", "6.6", "--out", str(work / "example-6.6"), "--rerun",
               str(work / "example-6.6.rrd"))
    shots = {"flight.png": ("turn-sdre.rrd", 45.0, "sim_time"),
             "mission.png": ("racetrack.rrd", 200.0, "sim_time"),
             "compare.png": ("compare.rrd", 45.0, "sim_time"),
             "example.png": ("example-6.6.rrd", 2000, "step")}
    for png, (rrd, t, timeline) in shots.items():
        # A viewer each: one keeps a layout per application, and each shot is of the file's own.
        with rerun_render.headless_viewer() as viewer:
            rerun_render.show(viewer, work / rrd, t, timeline)
            viewer.save_screenshot(str(IMG / png))
        _shrink(IMG / png)
        print(f"wrote docs/img/{png} ({rrd} at {timeline} {t:g})")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--check", action="store_true",
                   help="render one frame of a flight and check its views are drawn (for CI)")
    p.add_argument("--work", metavar="DIR", help="where the runs go (default: a temporary folder)")
    args = p.parse_args(argv)
    try:
        rerun_render.software_driver()
    except rerun_render.NoDriver as exc:
        print(f"screenshots: {exc}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(args.work or tmp)
        work.mkdir(parents=True, exist_ok=True)
        if args.check:
            return check(work)
        screenshots(work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
