"""The one helper behind every frozen result object's arrays in ``planners`` and ``pipeline``."""

from __future__ import annotations

import numpy as np


def readonly(values, dtype=float) -> np.ndarray:
    """A read-only copy of ``values`` as an array of ``dtype``: frozen dataclasses stay frozen."""
    array = np.array(values, dtype=dtype, copy=True)
    array.setflags(write=False)
    return array
