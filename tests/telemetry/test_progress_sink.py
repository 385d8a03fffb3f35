"""ProgressSink: the bar of a run drawn from its samples against meta["duration_s"], on terminals only."""

from __future__ import annotations

import io
import os
import select
import time

import numpy as np

from flightfaux.telemetry.progress import REDRAW_S
from flightfaux.telemetry.progress_sink import ProgressSink

META = {"columns": ("t_s",), "duration_s": 60.0}


def run(sink: ProgressSink) -> None:
    """Two blocks of 15 s, far enough apart in wall time for the bar to redraw."""
    sink.open(META)
    for t0 in (0.0, 15.0):
        t = np.linspace(t0, t0 + 15.0, 4)
        sink.samples(t, t[:, None])
        time.sleep(1.5 * REDRAW_S)
    sink.close({})
    sink.finish()


def read_all(master: int) -> bytes:
    """What was written to a pty whose terminal side is closed: read until it hangs up (EIO)."""
    drawn = b""
    while select.select([master], [], [], 2.0)[0]:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the terminal side is closed and all was read
            break
        if not chunk:
            break
        drawn += chunk
    os.close(master)
    return drawn


def test_draws_on_a_terminal():
    master, slave = os.openpty()
    tty = os.fdopen(slave, "w")
    run(ProgressSink("fly", stream=tty, min_wall_s=0.0))
    tty.close()
    drawn = read_all(master).decode()
    assert drawn.startswith("\rfly [") and drawn.endswith("\n")  # close ends the line
    last = drawn.split("\r")[-2]  # the line as it was left (the pty sends "\r\n" at the end)
    assert "t = 30.0/60.0 s" in last and " 50%" in last and "#" * 15 + "." * 15 in last


def test_silent_when_not_a_terminal():
    piped = io.StringIO()
    run(ProgressSink("fly", stream=piped, min_wall_s=0.0))
    assert piped.getvalue() == ""


def test_silent_without_a_duration():
    master, slave = os.openpty()
    tty = os.fdopen(slave, "w")
    sink = ProgressSink("replay", stream=tty, min_wall_s=0.0)
    sink.open({"columns": ("t_s",)})
    sink.samples(np.ones(1), np.ones((1, 1)))
    sink.close({})
    tty.close()
    assert read_all(master) == b""
