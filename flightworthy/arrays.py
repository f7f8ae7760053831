"""Read-only arrays: the one helper behind every frozen result object's arrays, in every package."""

from __future__ import annotations

import numpy as np


def readonly(values, dtype=float) -> np.ndarray:
    """A read-only copy of ``values`` as an array of ``dtype``: frozen dataclasses stay frozen."""
    return frozen(np.array(values, dtype=dtype, copy=True))


def frozen(array: np.ndarray) -> np.ndarray:
    """``array`` itself, marked read-only: for an array the caller has just built and shares with no one."""
    array.setflags(write=False)
    return array
