"""Export formats (pipeline/export/): QGroundControl .plan field by field, QGC WPL 110, KML and GeoJSON parsed back, Tacview ACMI.

The .plan checks follow QGroundControl's developer guide, "Plan File Format" (docs/geo.md cites it):
top level fileType/version/groundStation/mission/geoFence/rallyPoints, mission version 2 with
firmwareType, vehicleType, cruiseSpeed, hoverSpeed, plannedHomePosition [lat, lon, alt], items of
type SimpleItem with autoContinue, command, doJumpId, frame, params[7] (lat, lon, alt in 5-7).
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pipeline.config.scenario import load_scenario
from pipeline.errors import ConfigError
from pipeline.export.writer import NO_GEO_NOTE, Track, export, frame_of, read_track

KML = "{http://www.opengis.net/kml/2.2}"


@pytest.fixture(scope="module")
def dem_front():
    return load_scenario("dem_front")


def _planned(scenario) -> np.ndarray:
    a, b = np.array(scenario.start_m), np.array(scenario.goal_m)
    u = np.linspace(0.0, 1.0, 120)[:, None]
    samples = a + u * (b - a)
    samples[:, 1] += 600.0 * np.sin(np.pi * u[:, 0])
    samples[:, 2] += 250.0 * np.sin(np.pi * u[:, 0])
    return samples


def _track(samples: np.ndarray) -> Track:
    n = len(samples)
    t = np.arange(n) * 2.0
    velocity = np.gradient(samples, t, axis=0)
    return Track(t, samples, np.full(n, 0.1), np.full(n, 0.05), np.arctan2(velocity[:, 1], velocity[:, 0]),
                 np.full(n, 50.0), velocity)


def test_qgc_plan_fields_follow_qgroundcontrols_format(tmp_path, dem_front):
    samples = _planned(dem_front)
    result = export("qgc-plan", tmp_path / "m.plan", scenario=dem_front, planned_m=samples, rtl=True)
    plan = json.loads((tmp_path / "m.plan").read_text())
    assert plan["fileType"] == "Plan" and plan["version"] == 1 and plan["groundStation"] == "QGroundControl"
    assert plan["geoFence"] == {"circles": [], "polygons": [], "version": 2}
    assert plan["rallyPoints"] == {"points": [], "version": 2}
    mission = plan["mission"]
    assert mission["version"] == 2
    assert mission["firmwareType"] == 12  # MAV_AUTOPILOT_PX4
    assert mission["vehicleType"] == 1  # MAV_TYPE_FIXED_WING
    assert mission["globalPlanAltitudeMode"] == 2  # absolute (AMSL)
    assert mission["cruiseSpeed"] > 0 and mission["hoverSpeed"] > 0
    home = mission["plannedHomePosition"]
    lon0, lat0 = (float(v) for v in dem_front.terrain.geo.enu_to_lonlat(*dem_front.start_m[:2]))
    assert home[:2] == pytest.approx([lat0, lon0], abs=1e-9)
    assert home[2] == pytest.approx(float(dem_front.terrain.height(*dem_front.start_m[:2])))  # the ground under the start
    items = mission["items"]
    assert [i["doJumpId"] for i in items] == list(range(1, len(items) + 1))
    assert items[0]["command"] == 22 and items[-1]["command"] == 20  # takeoff ... return to launch
    assert {i["command"] for i in items[1:-1]} == {16}  # MAV_CMD_NAV_WAYPOINT
    for item in items:
        assert item["type"] == "SimpleItem" and item["autoContinue"] is True and item["frame"] == 0  # MAV_FRAME_GLOBAL
        assert len(item["params"]) == 7
    for item in items[:-1]:
        lat, lon, alt = item["params"][4:7]
        assert item["AltitudeMode"] == 2 and item["Altitude"] == alt and item["AMSLAltAboveTerrain"] is None
        assert 36.4 < lat < 36.8 and -84.5 < lon < -84.0
    first, last = items[0]["params"], items[-2]["params"]
    assert first[4:6] == pytest.approx([lat0, lon0], abs=1e-9) and first[6] == pytest.approx(dem_front.start_m[2])
    goal_lon, goal_lat = dem_front.terrain.geo.enu_to_lonlat(*dem_front.goal_m[:2])
    assert last[4:7] == pytest.approx([float(goal_lat), float(goal_lon), dem_front.goal_m[2]], abs=1e-9)
    assert len(items) - 1 == len(result.mission.waypoints_m)  # the takeoff is waypoint 0; RTL adds one


def test_qgc_wpl_110_is_tab_separated_with_home_first(tmp_path, dem_front):
    export("mavlink-wpl", tmp_path / "m.waypoints", scenario=dem_front, planned_m=_planned(dem_front))
    lines = (tmp_path / "m.waypoints").read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    rows = [line.split("\t") for line in lines[1:]]
    assert all(len(r) == 12 for r in rows)
    assert [int(r[0]) for r in rows] == list(range(len(rows)))
    assert rows[0][1] == "1" and all(r[1] == "0" for r in rows[1:])  # current: home
    assert {r[2] for r in rows} == {"0"} and rows[1][3] == "22" and {r[3] for r in rows[2:]} == {"16"}
    assert all(r[11] == "1" for r in rows)
    assert 36.4 < float(rows[1][8]) < 36.8 and -84.5 < float(rows[1][9]) < -84.0


def test_kml_parses_back_with_absolute_altitudes_and_violation_placemarks(tmp_path, dem_front):
    samples = _planned(dem_front)
    export("kml", tmp_path / "m.kml", scenario=dem_front, planned_m=samples, track=_track(samples))
    root = ET.parse(tmp_path / "m.kml").getroot()
    placemarks = root.findall(f"{KML}Document/{KML}Placemark")
    lines = {p.findtext(f"{KML}name"): p.find(f"{KML}LineString") for p in placemarks if p.find(f"{KML}LineString") is not None}
    assert set(lines) == {"planned path", "mission", "flown track"}
    geo = dem_front.terrain.geo
    for line in lines.values():
        assert line.findtext(f"{KML}altitudeMode") == "absolute"
    coords = np.array([[float(v) for v in c.split(",")] for c in lines["planned path"].findtext(f"{KML}coordinates").split()])
    x, y = geo.lonlat_to_enu(coords[:, 0], coords[:, 1])  # lon, lat order
    assert np.allclose(np.column_stack([x, y, coords[:, 2]]), samples, atol=0.01)
    points = [p for p in placemarks if p.find(f"{KML}Point") is not None]
    assert points, "the plan over the mountain front breaks limits: its violations are placemarks"
    assert all(p.find(f"{KML}Point/{KML}altitudeMode").text == "absolute" for p in points)
    assert {p.findtext(f"{KML}name").split(":")[0] for p in points} <= {"planned", "mission", "flown"}


def test_geojson_is_rfc_7946_lon_lat_alt(tmp_path, dem_front):
    samples = _planned(dem_front)
    export("geojson", tmp_path / "m.geojson", scenario=dem_front, planned_m=samples)
    data = json.loads((tmp_path / "m.geojson").read_text())
    assert data["type"] == "FeatureCollection" and "crs" not in data  # RFC 7946 section 4: WGS 84, no crs member
    kinds = {f["properties"]["name"]: f["geometry"]["type"] for f in data["features"]}
    assert kinds["planned path"] == "LineString" and kinds["mission"] == "LineString"
    planned = next(f for f in data["features"] if f["properties"]["name"] == "planned path")
    lon, lat, alt = planned["geometry"]["coordinates"][0]
    start_lon, start_lat = dem_front.terrain.geo.enu_to_lonlat(*dem_front.start_m[:2])
    assert (lon, lat) == pytest.approx((float(start_lon), float(start_lat)), abs=1e-8) and alt == dem_front.start_m[2]
    assert all(-180 <= f["geometry"]["coordinates"][0][0] <= 180 for f in data["features"] if f["geometry"]["type"] == "LineString")


def test_tacview_header_and_first_frame(tmp_path, dem_front):
    samples = _planned(dem_front)
    export("tacview", tmp_path / "f.acmi", scenario=dem_front, track=_track(samples))
    lines = (tmp_path / "f.acmi").read_text(encoding="utf-8").splitlines()
    assert lines[0] == "FileType=text/acmi/tacview" and lines[1] == "FileVersion=2.2"
    assert lines[2].startswith("0,ReferenceTime=") and lines[2].endswith("Z")
    first = lines.index("#0.00")
    object_id, rest = lines[first + 1].split(",", 1)
    assert object_id == "101"
    props = dict(p.split("=", 1) for p in rest.split(","))
    lon, lat, alt, roll, pitch, yaw = (float(v) for v in props["T"].split("|"))
    start_lon, start_lat = dem_front.terrain.geo.enu_to_lonlat(*dem_front.start_m[:2])
    assert (lon, lat, alt) == pytest.approx((float(start_lon), float(start_lat), dem_front.start_m[2]), abs=1e-6)
    assert roll == pytest.approx(math.degrees(0.1), abs=0.01) and pitch == pytest.approx(math.degrees(0.05), abs=0.01)
    heading = (90.0 - math.degrees(_track(samples).yaw_rad[0])) % 360.0
    assert yaw == pytest.approx(heading, abs=0.01)
    assert props["Type"] == "Air+FixedWing" and float(props["IAS"]) == 50.0
    assert lines[first + 2] == "#2.00"


def test_a_scenario_without_geo_reference_is_exported_at_the_default_point(tmp_path):
    scenario = load_scenario("paper")
    geo, notes = frame_of(scenario)
    assert notes == (NO_GEO_NOTE,)
    samples = np.linspace(scenario.start_m, scenario.goal_m, 30)
    result = export("geojson", tmp_path / "p.geojson", scenario=scenario, planned_m=samples)
    assert NO_GEO_NOTE in result.notes
    lon, lat, _ = json.loads((tmp_path / "p.geojson").read_text())["features"][0]["geometry"]["coordinates"][0]
    assert abs(lon - 7.0) < 0.01 and abs(lat - 45.0) < 0.01


def test_formats_without_their_input_are_refused_before_writing(tmp_path, dem_front):
    with pytest.raises(ConfigError, match="needs a planned path"):
        export("qgc-plan", tmp_path / "x.plan", scenario=dem_front, track=_track(_planned(dem_front)))
    with pytest.raises(ConfigError, match="needs a flown track"):
        export("tacview", tmp_path / "x.acmi", scenario=dem_front, planned_m=_planned(dem_front))
    assert not list(tmp_path.iterdir())


def test_a_logged_attitude_is_exported_as_logged_and_a_missing_one_derived(tmp_path):
    t = np.arange(0.0, 5.0, 0.05)
    columns = {"t_s": t, "x_m": 30.0 * t, "y_m": 0.0 * t, "z_m": 500.0 + 0.0 * t, "vx_mps": 30.0 + 0.0 * t,
               "vy_mps": 0.0 * t, "vz_mps": 0.0 * t, "roll_rad": 0.2 + 0.0 * t, "airspeed_mps": 31.0 + 0.0 * t}
    log = tmp_path / "flight.csv"
    log.write_text(",".join(columns) + "\n" + "\n".join(",".join(f"{columns[k][i]:.10g}" for k in columns)
                                                        for i in range(len(t))) + "\n", encoding="utf-8")
    track = read_track(log)
    assert np.allclose(track.roll_rad, 0.2) and np.allclose(track.airspeed_mps, 31.0)  # as logged
    assert np.allclose(track.yaw_rad, 0.0) and np.allclose(track.pitch_rad, 0.0)  # derived from the velocity


def waypoints_csv(job) -> str:
    """A format defined in this test module only: the planned samples as latitude, longitude, altitude."""
    return "lat_deg,lon_deg,alt_m\n" + "".join(f"{lat:.7f},{lon:.7f},{alt:.1f}\n" for lat, lon, alt in job.lla(job.planned_m))


def test_a_new_format_is_one_row_and_its_writer(tmp_path, dem_front):
    from pipeline.export.formats import FORMATS, PLAN, ExportFormat, registered
    from pipeline.export.writer import check_formats, to_lla

    planned = _planned(dem_front)
    with registered("waypoints-csv", ExportFormat("waypoints.csv", PLAN, f"{__name__}:waypoints_csv")):
        result = export("waypoints-csv", tmp_path / "w.csv", scenario=dem_front, planned_m=planned)
        lines = result.path.read_text().splitlines()
        assert lines[0] == "lat_deg,lon_deg,alt_m" and len(lines) == len(planned) + 1
        first = [float(v) for v in lines[1].split(",")]
        np.testing.assert_allclose(first, to_lla(dem_front.terrain.geo, planned[0])[0], atol=1e-6)
        assert result.format == "waypoints-csv" and result.mission is not None  # a format that takes a plan gets its checked mission
        with pytest.raises(ConfigError, match="needs a planned path"):
            check_formats(["waypoints-csv"], have_plan=False, have_flight=True)
        with pytest.raises(ValueError, match="exists"):
            with registered("waypoints-csv", FORMATS["kml"]):
                pass
    assert "waypoints-csv" not in FORMATS
    with pytest.raises(ConfigError, match="unknown format 'waypoints-csv'"):
        export("waypoints-csv", tmp_path / "x.csv", scenario=dem_front, planned_m=planned)


def test_tacview_heading_is_true_heading_on_a_grid_far_from_its_central_meridian(tmp_path):
    pytest.importorskip("pyproj")
    from tests.helpers.geo_terrain import write_far_scenario

    scenario = load_scenario(write_far_scenario(tmp_path, "utm32n"))
    samples = np.column_stack([np.full(50, 5000.0), np.linspace(3000.0, 8000.0, 50), np.full(50, 900.0)])  # grid north
    export("tacview", tmp_path / "f.acmi", scenario=scenario, track=_track(samples))
    lines = (tmp_path / "f.acmi").read_text(encoding="utf-8").splitlines()
    yaws = [float(line.split("T=", 1)[1].split(",")[0].split("|")[5]) for line in lines if line.startswith("101,")]
    convergence = float(scenario.terrain.geo.convergence_deg(5000.0, 5500.0))
    assert convergence > 1.9
    assert yaws == pytest.approx([convergence] * 50, abs=0.02)  # grid north is true heading +2.05 deg here
