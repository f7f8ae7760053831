"""``flightworthy fly``: files and columns written, bad input rejected with exit code 2, ``--report`` judging the flight."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest

from flight.log import FLIGHT_COLUMNS
from pipeline.cli.fly import parse_wind
from pipeline.cli.main import main
from pipeline.config.scenario import load_scenario
from pipeline.errors import ConfigError
from pipeline.flying import check_path_belongs
from pipeline.planning import read_path_json

REQUIRED = ("t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "roll_rad", "pitch_rad", "yaw_rad",
            "airspeed_mps", "terrain_m", "cross_track_m")


def _path_json(tmp_path):
    # A gentle curve across uav_hills from its start to its goal, above its hills (to 111 m, crossed at ~134 m), for the UAV.
    t = np.linspace(0.0, 1.0, 100)
    samples = np.column_stack([150.0 + 1500.0 * t, 200.0 + 800.0 * t + 300.0 * t**2, 60.0 + 10.0 * t + 75.0 * np.sin(np.pi * t)])
    payload = {"waypoints_m": samples[[0, 50, 99]].tolist(), "samples_m": samples.tolist(),
               "fitness": {"total": 0.0, "length": 0.0, "curvature": 0.0, "climb": 0.0, "collision": 0.0},
               "planner": "test", "seed": 0, "evaluations": 0}
    file = tmp_path / "path.json"
    file.write_text(json.dumps(payload))
    return file


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["nmpc", "l1"])
def test_fly_writes_flight_csv_and_tracking_json(tmp_path, controller):
    out = tmp_path / "out"
    code = main(["fly", "uav_hills", "--path", str(_path_json(tmp_path)), "--plant", "point-mass",
                 "--controller", controller, "--wind", "3@200", "--out", str(out)])
    assert code == 0
    with open(out / "flight.csv", newline="") as handle:
        rows = list(csv.reader(line for line in handle if not line.startswith("#")))  # the log's record line
    header = rows[0]
    assert set(REQUIRED) <= set(header) and tuple(header) == FLIGHT_COLUMNS
    table = np.array(rows[1:], dtype=float)
    assert len(table) > 100 and np.all(np.isfinite(table))
    tracking = json.loads((out / "tracking.json").read_text())
    assert tracking["termination"] == "goal_reached"
    assert tracking["controller"] == controller
    assert tracking["wind_speed_mps"] == 3.0 and tracking["wind_from_deg"] == pytest.approx(200.0)
    for key in ("cross_track_rms_m", "cross_track_max_m", "lateral_cross_track_rms_m", "vertical_cross_track_rms_m",
                "solve_time_median_s", "solve_time_p95_s", "solve_time_max_s", "fallbacks", "real_time_factor"):
        assert key in tracking
    assert tracking["cross_track_rms_m"] < 5.0
    assert (out / "flight.png").stat().st_size > 10_000


def _exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exit_:  # argparse rejects a malformed --wind itself
        return int(exit_.code)


@pytest.mark.parametrize("argv_tail, message", [
    (["--wind", "8-270"], "SPEED_MPS@FROM_DEG"),
    (["--controller", "pid"], "unknown controller"),
    (["--aircraft", "b747"], "--aircraft: unknown aircraft 'b747'"),
])
def test_fly_rejects_bad_input_with_exit_code_2(tmp_path, capsys, argv_tail, message):
    argv = ["fly", "uav_hills", "--path", str(_path_json(tmp_path)), "--plant", "point-mass", "--out", str(tmp_path / "o")]
    assert _exit_code(argv + argv_tail) == 2
    assert message in capsys.readouterr().err


def test_parse_wind_converts_degrees_from_north():
    speed, from_rad = parse_wind("8@90")
    assert speed == 8.0 and from_rad == pytest.approx(np.pi / 2)


@pytest.mark.slow
def test_fly_report_judges_the_flight_of_a_path_json(tmp_path, read_report):
    plan_dir, fly_dir = tmp_path / "plan", tmp_path / "fly"
    main(["plan", "uav_hills", "--planner", "cpso", "--seed", "1", "--budget", "400", "--quiet", "--out", str(plan_dir)])
    code = main(["fly", "uav_hills", "--path", str(plan_dir / "path.json"), "--plant", "point-mass", "--out", str(fly_dir), "--report"])
    report = read_report(fly_dir)
    assert report["basis"] == "flown"
    assert report["termination"] == json.loads((fly_dir / "tracking.json").read_text())["termination"]
    assert code == {"FLYABLE": 0, "NOT_FLYABLE": 1}[report["verdict"]]


def test_a_path_of_another_scenario_is_refused(tmp_path):
    uav_hills = load_scenario("uav_hills")
    planned = read_path_json(_path_json(tmp_path))
    check_path_belongs(planned, uav_hills, "path.json")  # its own: no error
    with pytest.raises(ConfigError, match="path.json: samples_m: the path's start .* is .* m from the start of open_plains"):
        check_path_belongs(planned, load_scenario("open_plains"), "path.json")
    named = dataclasses.replace(planned, scenario="c172p_valley")
    with pytest.raises(ConfigError, match="planned for scenario 'c172p_valley', not for uav_hills"):
        check_path_belongs(named, uav_hills, "path.json")
    far = planned.waypoints_m.copy()
    far[1, 0] = 5000.0
    with pytest.raises(ConfigError, match="waypoint 1 at \\(5000, .*\\) is outside the map of uav_hills"):
        check_path_belongs(dataclasses.replace(planned, waypoints_m=far), uav_hills, "path.json")


def test_fly_says_when_the_path_is_of_another_scenario(tmp_path, capsys):
    argv = ["fly", "open_plains", "--path", str(_path_json(tmp_path)), "--plant", "point-mass", "--out", str(tmp_path / "o")]
    assert _exit_code(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "it was planned for another scenario" in err[0]
    assert not (tmp_path / "o" / "flight.csv").exists()


def test_fly_says_when_repeated_path_samples_were_flown_as_one(tmp_path, capsys):
    file = _path_json(tmp_path)
    payload = json.loads(file.read_text())
    samples = payload["samples_m"]
    payload["samples_m"] = samples[:40] + [samples[39]] * 3 + samples[40:]  # three repeats of one sample
    file.write_text(json.dumps(payload))
    code = main(["fly", "uav_hills", "--path", str(file), "--plant", "point-mass", "--controller", "l1",
                 "--out", str(tmp_path / "out")])
    assert code == 0
    assert "note: 3 path samples closer than 5 cm to the previous one were flown as one" in capsys.readouterr().out
    assert json.loads((tmp_path / "out" / "tracking.json").read_text())["path_samples_merged"] == 3


def test_a_controller_faster_than_the_plant_is_refused_before_planning(tmp_path, capsys, tiny_scenario):
    scenario = tiny_scenario('[controller]\nrate_hz = 100.0\n')  # the aerosonde's JSBSim plant runs at 60 Hz
    out = tmp_path / "out"
    code = main(["fly", str(scenario), "--planner", "cpso", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "[controller] rate_hz" in err[0], err
    assert not (out / "path.json").exists()  # refused before the planner ran


@pytest.mark.slow
def test_fly_aircraft_plans_and_refines_for_the_airframe_that_flies(tmp_path):
    out = tmp_path / "out"
    main(["fly", "open_plains", "--aircraft", "c172p", "--planner", "cpso", "--seed", "1", "--plant", "point-mass",
          "--controller", "l1", "--out", str(out)])
    from aircraft.airframe import load_airframe

    limits = json.loads((out / "path.json").read_text())["limits"]
    assert limits["min_turn_radius_m"] == pytest.approx(load_airframe("c172p").envelope.min_turn_radius_m)  # not the aerosonde's
