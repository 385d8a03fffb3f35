"""flightfaux: faux-Riccati (SDRE and FPRE) control, the thesis's benchmark plants, and a UAV autopilot."""

import os

# The controllers solve many small dense problems (2x2 to 12x12); on a few cores a
# multi-threaded BLAS makes each ~10x slower.  Only effective before numpy is
# imported, and a value the user set wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
