"""``flightworthy check`` on real PX4 logs (tests/data/ulog, from PX4's pyulog repository): a flight judged on its
airborne part, said on screen and in the report; a vehicle that does not fly refused with the reason (docs/geo.md,
"PX4 ULog in check")."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("pyulog")
pyproj = pytest.importorskip("pyproj")

from pipeline.cli.main import main  # noqa: E402

ULOGS = Path(__file__).resolve().parents[2] / "data" / "ulog"


def _scenario_around(folder: Path, lat: float, lon: float, ground_m: float) -> Path:
    """A flat 4 km UTM 32N map (an ESRI grid and its .prj) centred on the log's place, start and goal 1.4 km apart."""
    x, y = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True).transform(lon, lat)
    n = 41
    rows = "\n".join(" ".join([f"{ground_m:g}"] * n) for _ in range(n))
    (folder / "flat.asc").write_text(f"ncols {n}\nnrows {n}\nxllcenter {x - 2000.0}\nyllcenter {y - 2000.0}\ncellsize 100\n{rows}\n")
    (folder / "flat.prj").write_text("EPSG:32632")
    path = folder / "here.toml"
    path.write_text(f'name = "here"\n[terrain]\nkind = "dem"\nfile = "flat.asc"\nceiling_m = 2000.0\n'
                    f"[start]\nposition_m = [1500.0, 1500.0, {ground_m + 100.0}]\n[goal]\nposition_m = [2500.0, 2500.0, {ground_m + 100.0}]\n")
    return path


def test_a_real_px4_flight_is_judged_on_its_airborne_part(tmp_path, capsys):
    scenario = _scenario_around(tmp_path, 47.3977418, 8.5455939, 487.0)  # PX4 SITL's home
    out = tmp_path / "out"
    code = main(["check", str(ULOGS / "sample_px4_events.ulg"), "--scenario", str(scenario), "--out", str(out), "--no-figures"])
    printed = capsys.readouterr().out
    report = json.loads((out / "report.json").read_text())
    assert code == {"FLYABLE": 0, "NOT_FLYABLE": 1}[report["verdict"]]  # a verdict, not a refusal
    part = report["judged_part"]
    assert (part["from_s"], part["to_s"]) == pytest.approx((16.74, 28.132))
    assert part["positions"] == "vehicle_global_position" and part["how"] == "vehicle_land_detected says airborne (landed = 0)"
    assert report["checks"]["flown"]["samples"] == part["samples"] == 57 and part["of"] == 109
    assert "judged 16.74 to 28.13 s of the log's 0.00 to 31.13 s (57 of 109 samples): vehicle_land_detected says airborne" in printed
    assert "Flight log:</b> judged 16.74 to 28.13 s" in (out / "report.html").read_text()
    assert report["diagnosis"].startswith("no plan was given")  # neither the planner nor a controller is blamed


def test_the_part_on_the_ground_is_refused_as_parked(tmp_path, capsys):
    scenario = _scenario_around(tmp_path, 47.3977418, 8.5455939, 487.0)
    code = main(["check", str(ULOGS / "sample_px4_events.ulg"), "--scenario", str(scenario), "--to-s", "15",
                 "--out", str(tmp_path / "out"), "--no-figures"])
    err = capsys.readouterr().err
    assert code == 2 and "a parked vehicle, not a flight: from 0.00 to 15.00 s its positions lie within" in err
    assert not (tmp_path / "out" / "report.json").exists()


def test_a_real_gps_only_log_that_never_moves_is_refused_as_parked(tmp_path, capsys):
    scenario = _scenario_around(tmp_path, 63.4170, 10.4082, 60.0)
    code = main(["check", str(ULOGS / "sample_log_small.ulg"), "--scenario", str(scenario), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    # its land detector says airborne from 2.36 to 3.51 s; its GPS (the only positions) moves less than a metre
    assert code == 2 and "sample_log_small.ulg: a parked vehicle, not a flight: from 2.36 to 3.51 s its positions lie within 0.57 m" in err
