"""The tactical UAV of thesis Chapter 7: parameters, equations of motion, SDC models, trim."""
