"""flightfaux: faux-Riccati (SDRE and FPRE) control, the thesis's benchmark plants, and a UAV autopilot."""

__version__ = "0.1.0"
