"""The dogleg round the wall (built-in ``wall_dogleg``: the aerosonde goes round the end of a ridge above
its ceiling, two ~135 deg turns) in 10 m/s of wind from 0, 90, 180 and 270 deg, through the user's own
command (``flightworthy batch`` on a batch file with four winds).

Each refined plan, refined in its wind, flies FLYABLE; where it does not, the plan's own check in that
wind fails and the diagnosis names the planner, never the flight. And the flight is judged in the
air: no "turns too tight" while the logged bank stays within the airframe's bank limit
(docs/flyability.md, "The flight in the air mass").
"""

from __future__ import annotations

import json

import pytest

from pipeline.cli.main import main

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]

BATCH = """\
[batch]
scenarios = ["wall_dogleg"]
planners = ["ipso"]
root_seed = 2027
winds = [
  { name = "from_n", speed_mps = 10.0, from_deg = 0.0 },
  { name = "from_e", speed_mps = 10.0, from_deg = 90.0 },
  { name = "from_s", speed_mps = 10.0, from_deg = 180.0 },
  { name = "from_w", speed_mps = 10.0, from_deg = 270.0 },
]
"""
WINDS = ("from_n", "from_e", "from_s", "from_w")


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    root = tmp_path_factory.mktemp("dogleg")
    (root / "batch.toml").write_text(BATCH, encoding="utf-8")
    out = root / "out"
    code = main(["batch", str(root / "batch.toml"), "--out", str(out), "--executor", "process", "--workers", "2", "--quiet"])
    assert code in (0, 1)  # every job planned, flown and judged: no ERROR, no usage error
    found = {}
    for path in (out / "wall_dogleg").glob("*/seed-0/report.json"):
        report = json.loads(path.read_text(encoding="utf-8"))
        found[report["batch"]["job"]["wind"]["name"]] = report
    assert sorted(found) == sorted(WINDS)
    return found


@pytest.mark.parametrize("wind", WINDS)
def test_the_refined_dogleg_flies_in_its_wind_or_the_planner_is_blamed(reports, wind):
    report = reports[wind]
    assert report["termination"] == "goal_reached", report["reasons"]
    if report["verdict"] == "FLYABLE":
        return
    planned = [v for v in report["violations"]["planned"] if v["sustained"]]
    assert planned, f"{wind}: NOT_FLYABLE with a plan that keeps its limits in the wind: {report['reasons']}"
    assert report["diagnosis"].startswith("the planner asked for"), report["diagnosis"]


@pytest.mark.parametrize("wind", WINDS)
def test_no_turn_is_too_tight_while_the_bank_is_within_its_limit(reports, wind):
    report = reports[wind]
    flown = report["checks"]["flown"]
    bank_limit_rad = report["air"]["aircraft_limits"]["max_bank_rad"]
    curvature = [v for v in report["violations"]["flown"] if v["kind"] == "curvature" and v["sustained"]]
    if flown["max_bank_rad"] <= bank_limit_rad * (1 + flown["tolerance"]):
        assert not curvature, f"{wind}: 'turns too tight' with the bank at most {flown['max_bank_rad']:.3f} rad"
