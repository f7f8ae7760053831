"""Seeds (pipeline/seeds.py): job seeds from labels, turbulence seeds of a plan flown N times."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from pipeline.seeds import derive_seed, turbulence_seeds


def test_the_first_turbulence_seed_is_the_jobs_own_and_the_others_are_derived_from_it():
    seeds = turbulence_seeds(1234, 5)
    assert seeds[0] == 1234  # one flight flies as a job always has
    assert seeds[1:] == tuple(derive_seed(1234, "turbulence", k) for k in range(1, 5))
    words = [1234, *(zlib.crc32(label.encode()) for label in ("turbulence", "3"))]  # numpy's SeedSequence, by hand
    assert seeds[3] == int(np.random.SeedSequence(words).generate_state(1, dtype=np.uint32)[0])
    assert len(set(seeds)) == 5 and all(0 <= s < 2**32 for s in seeds[1:])


def test_more_flights_extend_the_seeds_of_fewer():
    assert turbulence_seeds(7, 10)[:4] == turbulence_seeds(7, 4)
    assert turbulence_seeds(7, 1) == (7,)
    assert turbulence_seeds(8, 3)[1:] != turbulence_seeds(7, 3)[1:]  # another job, other turbulence


def test_a_plan_is_flown_at_least_once():
    with pytest.raises(ValueError, match="at least once"):
        turbulence_seeds(7, 0)
