"""Stacked small matrices: what lets one code path advance one run or a batch of runs.

A state may carry a leading batch axis, x of shape (B, n), and a matrix one too,
M of shape (B, n, m); a matrix without it (a constant B or H) broadcasts over the
batch.  numpy's ``@``, ``.mT`` and ``np.linalg`` already broadcast, and they do so
slice by slice with the same kernels as for one matrix, so a point of a batch is
computed to the bit as the same point run alone.  This module fills the gaps.
"""

from __future__ import annotations

import numpy as np


def matvec(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """M x for M of shape (..., n, m) and x of shape (..., m)."""
    return (M @ x[..., None])[..., 0]


def vector(*components) -> np.ndarray:
    """The vector of shape (..., k) whose last axis holds ``components`` (scalars or (...) arrays)."""
    return np.stack(np.broadcast_arrays(*components), axis=-1)

