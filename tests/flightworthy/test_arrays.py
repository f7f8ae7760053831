"""flightworthy.arrays: read-only copies and arrays frozen in place."""

from __future__ import annotations

import numpy as np
import pytest

from flightworthy.arrays import frozen, readonly


def test_readonly_copies_and_refuses_writes():
    source = np.arange(3)
    array = readonly(source)
    assert array.dtype == float and not array.flags.writeable
    source[0] = 7
    assert array[0] == 0.0  # a copy: the caller's array stays the caller's
    with pytest.raises(ValueError, match="read-only"):
        array[1] = 1.0
    assert readonly([1, 2], dtype=np.int64).dtype == np.int64


def test_frozen_marks_the_array_itself():
    array = np.zeros(2)
    assert frozen(array) is array and not array.flags.writeable
