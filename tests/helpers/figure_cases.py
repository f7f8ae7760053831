"""Figures of every kind drawn from realistic inputs, for the figure tests: a turn in a west wind over
open_plains (planned as a ground circle, flown as an air-relative turn at 32.5 deg of bank, so that
the plan breaks its limits in the wind but not in calm air and the flight banks beyond its limit),
the paper scenario's looping path (``plan paper``'s path.png), an exported KML read back over
dem_front (``export --map-png``) and a batch scenario page's overview."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from pipeline.config.scenario import load_scenario
from pipeline.flyability.limits import judging_limits
from pipeline.flyability.trajectory import Trajectory, planned_trajectory
from pipeline.reporting import CheckRequest, make_check_report

AIRSPEED_MPS = 25.0
WIND_MPS = (8.0, 0.0, 0.0)  # 8 m/s from 270 deg: blowing east
TRACKING = {"controller": "nmpc", "aircraft": "aerosonde", "plant": "jsbsim", "termination": "goal_reached",
            "wind_speed_mps": 8.0, "wind_from_deg": 270.0, "turbulence": "light"}


def air_turn_flight(scenario, *, radius_m: float = 100.0, rate_hz: float = 20.0) -> Trajectory:
    """East for 12 s, a left turn of ``radius_m`` through the air to north, north for 25 s with a 2 m/s climb
    from 30 s on; at 25 m/s airspeed in :data:`WIND_MPS`, logged roll and airspeed (a coordinated turn)."""
    omega = AIRSPEED_MPS / radius_m
    t_turn_s = 0.5 * math.pi / omega
    t = np.arange(0.0, 12.0 + t_turn_s + 25.0, 1.0 / rate_hz)
    heading = np.clip((t - 12.0) * omega, 0.0, 0.5 * math.pi)  # from east, counter-clockwise
    turning = (t > 12.0) & (t < 12.0 + t_turn_s)
    vz = np.where(t > 30.0, 2.0, 0.0)
    velocity = np.column_stack([AIRSPEED_MPS * np.cos(heading) + WIND_MPS[0], AIRSPEED_MPS * np.sin(heading), vz])
    position = np.array(scenario.start_m) + np.vstack([np.zeros(3), np.cumsum(velocity[:-1], axis=0) / rate_hz])
    roll = np.where(turning, math.atan(AIRSPEED_MPS * omega / 9.80665), 0.0)
    return Trajectory(t, position, velocity, roll_rad=roll, airspeed_mps=np.hypot(AIRSPEED_MPS, vz),
                      cross_track_m=0.5 * np.sin(0.3 * t))


def ground_circle_plan(scenario, *, radius_m: float = 200.0) -> np.ndarray:
    """The planned path: east 300 m, a quarter circle of ``radius_m`` over the ground to north, north 600 m."""
    start = np.array(scenario.start_m, float)
    east = start + np.column_stack([np.linspace(0.0, 300.0, 13), np.zeros(13), np.zeros(13)])
    angle = np.linspace(0.0, 0.5 * math.pi, 25)[1:]
    centre = east[-1] + (0.0, radius_m, 0.0)
    arc = np.column_stack([centre[0] + radius_m * np.sin(angle), centre[1] - radius_m * np.cos(angle), np.full(24, start[2])])
    north = arc[-1] + np.column_stack([np.zeros(24), np.linspace(0.0, 600.0, 25)[1:], np.zeros(24)])
    return np.vstack([east, arc, north])


@functools.lru_cache(maxsize=2)
def windy_turn_report(figures: bool = True):
    """The report of :func:`air_turn_flight` against :func:`ground_circle_plan` in :data:`WIND_MPS` over open_plains."""
    scenario = load_scenario("open_plains")
    samples = ground_circle_plan(scenario)
    return scenario, make_check_report(CheckRequest(
        terrain=scenario.terrain, limits=judging_limits(scenario), scenario=scenario, termination="goal_reached",
        planned=planned_trajectory(None, samples, AIRSPEED_MPS, wind_mps=WIND_MPS),
        planned_calm=planned_trajectory(None, samples, AIRSPEED_MPS), flown=air_turn_flight(scenario),
        wind_mps=WIND_MPS, tracking=TRACKING, seed=7, planner={"name": "ipso", "seed": 7}, speed_mps=AIRSPEED_MPS,
        figures=figures,
    ))


def figure_makers() -> dict[str, Callable]:
    """Name -> a function drawing one figure of the project on fresh axes (each returns the figure)."""
    from pipeline.export.writer import Track, export, frame_of
    from pipeline.flyability.report import operating_speeds
    from pipeline.plots import report as plots
    from pipeline.plots.batch import JobTracks, draw_scenario_figure
    from pipeline.plots.geo_map import kml_map_figure
    from pipeline.plots.path import path_figure
    from pipeline.plots.terrain import terrain_figure

    def report_case():
        scenario, made = windy_turn_report(figures=False)
        return scenario, made.planned, made.flown

    def with_report(draw):
        def make():
            scenario, planned, flown = report_case()
            return draw(scenario, planned, flown)
        return make

    def paper_path():
        from planners.fitness import PaperFitness
        from planners.path import SplineBasis

        scenario = load_scenario("paper")
        fitness = PaperFitness(scenario.terrain, scenario.start_m, scenario.goal_m, SplineBasis(4, 100))
        # a loop beyond the map's edges, as IPSO's paper-mode paths make (the view widens)
        inner = np.array([[-15.0, 60.0, 120.0], [40.0, 115.0, 140.0], [110.0, 60.0, 140.0], [60.0, -5.0, 120.0]])
        path = fitness.path(inner.ravel())
        return path_figure(scenario.terrain, path.samples_m, path.waypoints_m, ceiling_m=scenario.ceiling_m,
                           title="paper: ipso path (seed 1, 2000 evaluations, limits paper)",
                           subtitle="fitness 1553 = length 594.4 + curvature 958.6 + climb 0 + collision 0")

    def kml_map(tmp=None):
        import tempfile
        from pathlib import Path

        scenario = load_scenario("dem_front")
        a, b = np.array(scenario.start_m), np.array(scenario.goal_m)
        u = np.linspace(0.0, 1.0, 120)[:, None]
        samples = a + u * (b - a)
        samples[:, 1] += 600.0 * np.sin(np.pi * u[:, 0])
        n = len(samples)
        t = np.arange(n) * 2.0
        velocity = np.gradient(samples, t, axis=0)
        track = Track(t, samples, np.full(n, 0.1), np.full(n, 0.05), np.arctan2(velocity[:, 1], velocity[:, 0]),
                      np.full(n, 50.0), velocity)
        with tempfile.TemporaryDirectory() as folder:
            kml = Path(folder) / "map.kml"
            export("kml", kml, scenario=scenario, planned_m=samples, track=track)
            return kml_map_figure(scenario.terrain, frame_of(scenario)[0], kml,
                                  title="dem_front: map.kml read back over the terrain")

    def scenario_page():
        scenario = load_scenario("open_plains")
        s = np.linspace(0.0, 1.0, 50)
        tracks = []
        for i, (planner, verdict) in enumerate((("abc", "FLYABLE"), ("cmaes", "FLYABLE"), ("ipso", "NOT_FLYABLE"),
                                                ("cpso", "ERROR"))):
            xy = np.column_stack([150.0 + 1300.0 * s, 150.0 + 1300.0 * s + 150.0 * i * np.sin(np.pi * s), 120.0 + 20 * s])
            tracks.append(JobTracks(planner=planner, verdict=verdict, label=planner, planned_m=xy, flown_m=xy,
                                    violations=(("curvature", xy[20:25]),) if verdict != "FLYABLE" else ()))
        return draw_scenario_figure(scenario, tracks, wind=(6.0, math.radians(270.0), "moderate"), reuse=False)

    def terrain_page():
        scenario = load_scenario("dem_front")
        return terrain_figure(scenario.terrain, start_m=scenario.start_m, goal_m=scenario.goal_m,
                              ceiling_m=scenario.ceiling_m, title="dem_front")

    return {
        "report overview": with_report(lambda s, p, f: plots.overview_figure(
            s.terrain, planned=p, flown=f, start_m=s.start_m, goal_m=s.goal_m, ceiling_m=s.ceiling_m,
            wind=(8.0, math.radians(270.0), "light"))),
        "report altitude": with_report(lambda s, p, f: plots.altitude_profile_figure(planned=p, flown=f)),
        "report limits": with_report(lambda s, p, f: plots.limits_figure(planned=p, flown=f)),
        "report air": with_report(lambda s, p, f: plots.air_figure(flown=f, planned=p, operating=operating_speeds(s),
                                                                   energy_window_s=7.1)),
        "report cross-track": with_report(lambda s, p, f: plots.cross_track_figure(
            f.t_s, {"cross_track_m": np.sin(f.t_s), "lateral_cross_track_m": np.cos(f.t_s)})),
        "plan paper path.png": paper_path,
        "export --map-png": kml_map,
        "batch scenario page": scenario_page,
        "terrain.png": terrain_page,
    }
