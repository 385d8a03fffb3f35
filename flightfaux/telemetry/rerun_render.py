"""Recordings drawn by the real Rerun viewer, headless: screenshots, and a check that views are drawn.

The viewer runs without a window on the software Vulkan driver (Mesa's lavapipe, Debian's
``mesa-vulkan-drivers``).  Rerun's own ``--screenshot-to`` fires before a recording has
loaded, so the viewer is driven instead: spawned headless, told to open the file, moved to
a time, then asked for a screenshot of the whole viewer or of one view.

:func:`drawn_pixels` is how a screenshot is judged: the number of its pixels that carry
colour.  The viewer's background, grid, axes and text are grey; what the data draws (the
track, the aircraft, series lines and their legend, a map's track) is coloured, so an empty
canvas scores zero whatever its size.
"""

from __future__ import annotations

import glob
import os
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

DRIVER_GLOB = "/usr/share/vulkan/icd.d/lvp_icd.*.json"  # lavapipe's manifest, per architecture
INSTALL_HINT = "apt-get install mesa-vulkan-drivers"
CHROMA_MIN = 60 / 255        # a pixel is coloured when max - min of its channels exceeds this
LOAD_TIMEOUT_S = 30.0        # for the viewer to load a recording (a few seconds for a flight)
SETTLE_S = 2.0               # after moving the time cursor, for the views to draw the new time
PORT = 9890                  # the headless viewer's port (not Rerun's default, which a user's viewer may hold)


class NoDriver(RuntimeError):
    """No software Vulkan driver: the message says what to install."""


def software_driver() -> str:
    """The lavapipe driver's manifest, or NoDriver naming the package to install."""
    found = sorted(glob.glob(DRIVER_GLOB))
    if not found:
        raise NoDriver(f"no software Vulkan driver ({DRIVER_GLOB} is missing): install it "
                       f"with `{INSTALL_HINT}`")
    return found[0]


@contextmanager
def headless_viewer(port: int = PORT):
    """A headless viewer on the software driver, quit on exit."""
    from rerun.experimental import ViewerClient

    from flightfaux.telemetry.rerun_sink import viewer_executable

    viewer = viewer_executable()
    if viewer is None:
        raise NoDriver("no Rerun viewer found: pip install rerun-sdk")
    before = dict(os.environ)
    # The viewer inherits the environment: the driver, and errors only (a software rasterizer's
    # warnings are expected here).
    os.environ.update(VK_ICD_FILENAMES=software_driver(), RUST_LOG="error")
    if not os.environ.get("XDG_RUNTIME_DIR"):  # where a display server would put its sockets
        os.environ["XDG_RUNTIME_DIR"] = tempfile.mkdtemp(prefix="flightfaux-viewer-")
    try:
        client = ViewerClient.spawn(headless=True, port=port, executable_path=viewer)
    finally:
        os.environ.clear()
        os.environ.update(before)
    try:
        yield client
    finally:
        client.quit()


def show(client, rrd: str | Path, time_s: float, timeline: str = "sim_time") -> None:
    """Open ``rrd`` (replacing what was open) and move the viewer to ``time_s``, paused."""
    client.close("all")
    client.open(str(Path(rrd).resolve()))
    deadline = time.monotonic() + LOAD_TIMEOUT_S
    while True:
        state = client.get_state()
        lines = [t for r in state.recordings for t in r.timelines if t.name == timeline]
        if not state.loading and lines and state.views:
            break
        if time.monotonic() > deadline:
            raise TimeoutError(f"the viewer did not load {rrd} within {LOAD_TIMEOUT_S:.0f} s")
        time.sleep(0.2)
    if timeline == "sim_time":  # a flight's, in seconds; an example's discrete runs count steps
        client.set_time(timeline, duration=float(time_s), play_state="paused")
    else:
        client.set_time(timeline, sequence=int(time_s), play_state="paused")
    time.sleep(SETTLE_S)


def drawn_pixels(png: str | Path) -> int:
    """How many of the image's pixels are coloured (see the module's docstring)."""
    import matplotlib.image

    rgb = matplotlib.image.imread(str(png))[..., :3].astype(float)
    if rgb.max() > 1.0:  # 8-bit PNGs read as 0-255 on some backends
        rgb /= 255.0
    chroma = rgb.max(axis=-1) - rgb.min(axis=-1)
    return int(np.count_nonzero(chroma > CHROMA_MIN))


def screenshot_views(client, out_dir: Path, classes: tuple[str, ...]) -> dict[str, tuple[Path, int]]:
    """One PNG per drawn view of the given classes ("3D", "Map", "TimeSeries", ...): name ->
    (file, drawn pixels).  A view in a tab that is not shown is not drawn, and not in the result."""
    out_dir.mkdir(parents=True, exist_ok=True)
    shots = {}
    for view in client.get_state().views:
        if view.view_class in classes and view.visible:
            png = out_dir / (view.view_class + "_" + "".join(
                c if c.isalnum() else "_" for c in view.name) + ".png")
            try:
                client.save_screenshot(str(png.resolve()), view_id=view.view_id)
            except ConnectionError as exc:  # the viewer's answer for a view it does not draw
                if "NotFound" in str(exc):
                    continue
                raise
            shots[f"{view.view_class}: {view.name}"] = (png, drawn_pixels(png))
    return shots
