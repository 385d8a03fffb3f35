import os

# Before numpy is imported by any test module: see flightfaux/__init__.py.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
