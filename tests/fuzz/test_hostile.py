"""The hostile classes of tests/fuzz/run.py in the suite, a cycle of cases each (the FIFO class whole):
every case ends as it says it must, with no internal error and no hang (docs/hardening.md, "Fuzz tests")."""

from __future__ import annotations

import signal

import numpy as np
import pytest

from tests.fuzz.hostile import IN_PROCESS, make_base
from tests.fuzz.run import BAD, _alarm, judge, run_one

COUNTS = {"fifo": 11, "bigint": 6, "nesting": 6, "encoding": 15, "side-file": 4, "output": 9, "input-name": 14, "bound": 16}


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return make_base(tmp_path_factory.mktemp("hostile_base"))


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(COUNTS))
def test_hostile_class_ends_as_each_case_says(tmp_path, base, kind):
    assert set(COUNTS) == set(IN_PROCESS)
    previous = signal.signal(signal.SIGALRM, _alarm)
    wrong = []
    try:
        for i in range(COUNTS[kind]):
            folder = tmp_path / f"{kind}_{i}"
            folder.mkdir()
            case = IN_PROCESS[kind](i, np.random.default_rng([7, i]), folder, base)
            counted, message = judge(case, *run_one(case.argv, 60.0))
            if counted in BAD:
                wrong.append(f"{kind} {i} ({counted}): {message}")
    finally:
        signal.signal(signal.SIGALRM, previous)
    assert not wrong, "\n".join(wrong)
