#!/usr/bin/env python3
"""Set up the project's virtual environment (.venv) if needed, then run a task in it.

    python3 tasks.py demo     # the main job: fly the thesis's coordinated turn, cases 1 and 2
    python3 tasks.py test     # the whole test suite
    python3 tasks.py run ARGS # any flightfaux command, e.g. `run example 5.2`

Needs only Python >= 3.11 with venv and pip; everything else comes from pyproject.toml.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
STAMP = VENV / ".flightfaux-installed"
MAVPROXY = "MAVProxy==1.8.75"


def _python() -> Path:
    return BIN / ("python.exe" if os.name == "nt" else "python")


def ensure_env() -> Path:
    """Create .venv and install the project with its test extra; redo when pyproject changes."""
    digest = hashlib.sha256((ROOT / "pyproject.toml").read_bytes() + MAVPROXY.encode()).hexdigest()
    if not _python().exists():
        print("tasks: creating .venv", flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    if not STAMP.exists() or STAMP.read_text() != digest:
        print("tasks: installing flightfaux and its dependencies into .venv", flush=True)
        pip = [_python(), "-m", "pip", "install", "-q", "--disable-pip-version-check"]
        subprocess.run([*pip, "-e", f"{ROOT}[test]"], check=True)
        # A real headless ground station for the MAVLink tests, without its GUI stack.
        subprocess.run([*pip, "--no-deps", MAVPROXY], check=True)
        STAMP.write_text(digest)
    return _python()


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    task, rest = argv[0], argv[1:]
    tasks = {  # each task: the commands to run in .venv, in order
        "demo": [["-m", "flightfaux", "fly", case, *rest]
                 for case in ("coordinated-turn", "coordinated-turn-turbulent")],
        "test": [["-m", "pytest", "-q", *rest]],
        "run": [["-m", "flightfaux", *rest]],
    }
    if task not in tasks:
        print(f"tasks: unknown task {task!r}; choose one of {', '.join(tasks)}", file=sys.stderr)
        return 2
    py = ensure_env()
    for command in tasks[task]:
        rc = subprocess.run([py, *command], cwd=ROOT).returncode
        if rc:
            return rc
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
