"""Importable helpers of the test suite, ``tests.helpers.<module>``: what a fixture cannot be.

Classes and constants that tests use at import time (terrains, envelopes, the flight-log cases), and the
toy batch job kind, which worker processes import by its module name. The fixtures, and the one copy of
each helper that test files used to repeat, are in ``tests/conftest.py``.

No module here may share a name with a project package (``flight``, ``aircraft``, ...): ``batch_testkit``
also runs as a script, with this folder first on ``sys.path``.
"""

from pathlib import Path

TESTS_DIR = Path(__file__).resolve().parents[1]
DATA_DIR = TESTS_DIR / "data"  # small DEM and scenario files (tests/data)
GOLDEN_DIR = TESTS_DIR / "golden"  # the golden batch: its files and the expected results (tests/golden)
