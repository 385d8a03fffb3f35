"""The dual-loop SDRE/FPRE tracking autopilot of thesis Chapter 7."""
