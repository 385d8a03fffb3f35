"""Sinks: everything that reads a run (files, MAVLink, Rerun, figures) and never changes it."""
