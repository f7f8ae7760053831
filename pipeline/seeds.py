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


TURBULENCE_LABEL = "turbulence"


def turbulence_seeds(job_seed: int, count: int) -> tuple[int, ...]:
    """The turbulence seeds of ``count`` flights of one plan (docs/batch.md, "Flyability as a probability").

    The first is the job's own seed, so one flight is the flight a job has always flown; flight
    k >= 1 gets ``derive_seed(job_seed, "turbulence", k)``. The list for N flights is the first N of
    the list for more: adding flights never changes the earlier ones.
    """
    if count < 1:
        raise ValueError(f"a plan is flown at least once, got {count} flights")
    return (int(job_seed),) + tuple(derive_seed(job_seed, TURBULENCE_LABEL, k) for k in range(1, count))
