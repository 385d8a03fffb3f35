"""Simulation: the one loop, its results, and the examples' entry to it."""

from flightfaux.sim.loop import Result, run
from flightfaux.sim.simulate import simulate
from flightfaux.sim.trajectory import Trajectory

__all__ = ["Result", "run", "simulate", "Trajectory"]
