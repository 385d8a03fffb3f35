"""Simulation: the loop and its results."""

from flightfaux.sim.loop import simulate
from flightfaux.sim.trajectory import Trajectory

__all__ = ["simulate", "Trajectory"]
