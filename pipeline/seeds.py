"""Seeds derived from one root seed and stable labels (docs/architecture.md).

``zlib.crc32`` of each label, never ``hash()`` (salted per process), feeds a ``SeedSequence`` with
the root seed, so a job's seed depends only on its own labels: adding a scenario or a planner
never reshuffles the seeds of other jobs.
"""

from __future__ import annotations

import zlib

import numpy as np


def derive_seed(root_seed: int, *labels: object) -> int:
    """A 32-bit seed for the job named by ``labels`` (strings or ints) under ``root_seed``."""
    words = [int(root_seed)] + [zlib.crc32(str(label).encode("utf-8")) for label in labels]
    return int(np.random.SeedSequence(words).generate_state(1, dtype=np.uint32)[0])
