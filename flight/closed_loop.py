"""The closed loop: a controller at its own rate commanding a plant stepped at its rate (120 Hz).

The aircraft starts trimmed on the path start, aligned with the path tangent, at the cruise
airspeed (:func:`initial_condition`). The flight ends when the aircraft is within
``goal_radius_m`` of the goal (while projected near the path's end) or has passed the end of the
path (``GOAL_REACHED``), when the plant
reports a termination (terrain strike, stall, ...), or at ``max_time_s`` (``TIMEOUT``).

Between two events (a control step, a log row) the plant is advanced in one call
(:func:`aircraft.plant.advance`: the same steps, without a state object per 120 Hz step), and
the terrain column of the log is evaluated once for all rows at the end (one vectorized call).
The log's rows are projected on the path after the flight, or when a row could reach the goal
(:class:`flight.log_rows.LogRows`): the same rows and the same end as a projection per row.

No flight runs without end: it gets a CPU-time budget from its simulated time limit
(:func:`cpu_budget_s`: the loop must run at least at half of real time, which every controller
here beats by an order of magnitude); past it the flight ends ``cpu_budget_exceeded``, with its log.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from aircraft.plant import advance
from aircraft.types import Command, InitialCondition, Termination, TrimError
from flight.controller import ControllerStats
from flight.log import CONTROLLER_STEP_COLUMNS, FlightLog
from flight.log_rows import LogRows
from flight.reference import Reference
from flightworthy.protocols import Controller, HeightField, Plant

CPU_BUDGET_BASE_S = 30.0  # CPU seconds every flight may take, whatever its length (start-up, trim)
CPU_BUDGET_PER_SIMULATED_S = 0.5  # and per simulated second: at least 2x real time
MIN_CONTROLLER_RATE_HZ = 1.0  # below this the goal radius (3 control periods of flight) spans kilometres


def cpu_budget_s(max_time_s: float) -> float:
    """The CPU seconds a flight of at most ``max_time_s`` simulated seconds may take."""
    return CPU_BUDGET_BASE_S + CPU_BUDGET_PER_SIMULATED_S * float(max_time_s)


def check_rates(controller_rate_hz: float, plant_dt_s: float) -> None:
    """ValueError unless ``MIN_CONTROLLER_RATE_HZ <= controller_rate_hz <= the plant's rate``."""
    plant_hz = 1.0 / plant_dt_s
    if not MIN_CONTROLLER_RATE_HZ <= controller_rate_hz <= plant_hz:
        raise ValueError(f"the controller rate must be {MIN_CONTROLLER_RATE_HZ:g} to {plant_hz:g} Hz (the plant's rate), "
                         f"got {controller_rate_hz:g}")


def initial_condition(reference: Reference, airspeed_mps: float, wind_mps=(0.0, 0.0, 0.0)) -> InitialCondition:
    """Trimmed on the path start at ``airspeed_mps``, its ground track along the path tangent.

    With a known steady wind the air course is crabbed into it (wind correction angle), so the
    flight does not start by drifting off the path.
    """
    ref = reference.at(0.0)
    t = ref.tangent
    course = math.atan2(t[1], t[0])
    w = np.asarray(wind_mps, dtype=float).reshape(3)
    w_left = -t[1] * w[0] + t[0] * w[1]
    horizontal_air = max(airspeed_mps * math.cos(float(ref.flight_path_rad)), 1.0)
    course -= math.asin(max(-1.0, min(1.0, w_left / horizontal_air)))
    return InitialCondition(
        position_m=ref.position_m, course_rad=course, flight_path_rad=float(ref.flight_path_rad),
        airspeed_mps=float(airspeed_mps),
    )


def fly(plant: Plant, controller: Controller, reference: Reference, *, initial: InitialCondition, seed: int | None,
        controller_rate_hz: float, goal_radius_m: float, max_time_s: float,
        terrain: HeightField | None = None, log_rate_hz: float = 20.0,
        callback: Callable | None = None, cpu_budget: float | None = None) -> FlightLog:
    """Fly ``reference`` with ``controller`` on ``plant`` and return the :class:`FlightLog`.

    ``terrain.height(x, y)`` gives the terrain column (else the plant's ``terrain_m``);
    ``callback(state, command, stats)`` is called after every control step; ``cpu_budget``
    (CPU s) defaults to :func:`cpu_budget_s` of ``max_time_s``. ValueError for a controller rate
    outside :func:`check_rates`.
    """
    check_rates(controller_rate_hz, plant.dt_s)
    tic = (time.perf_counter(), time.process_time())
    cpu_deadline_s = tic[1] + (cpu_budget_s(max_time_s) if cpu_budget is None else float(cpu_budget))
    steps_per_control = max(1, int(round(1.0 / (controller_rate_hz * plant.dt_s))))
    steps_per_log = max(1, int(round(1.0 / (log_rate_hz * plant.dt_s))))
    max_steps = int(math.ceil(max_time_s / plant.dt_s))
    control_rows: list[tuple] = []
    clock = time.process_time  # CPU time: the accounting survives a busy machine
    window = 4.0 * max(initial.airspeed_mps, 1.0) + 50.0
    rows = LogRows(reference, window_m=window, goal_radius_m=goal_radius_m)
    t0 = clock()
    try:
        state = plant.reset(initial, seed=seed)  # the trim is the plant's work too
    except TrimError:  # no flight: an empty log that says why
        return _flight_log(rows, control_rows, Termination.TRIM_FAILED, controller, plant, reference,
                           steps_per_control, steps_per_log, tic, initial.position_m, goal_radius_m)
    t1 = clock()
    controller.reset(reference, state)
    plant_s, controller_s = t1 - t0, clock() - t1
    command: Command | None = None
    stats: ControllerStats | None = None
    termination = Termination.TIMEOUT
    step = 0
    while True:
        if step % steps_per_control == 0:
            t0 = clock()
            command, stats = controller.step(state)
            controller_s += clock() - t0
            control_rows.append((state.t_s, stats.status, stats.iterations, stats.solve_time_s, stats.fallback,
                                 stats.solve_cpu_time_s))
            if callback is not None:
                callback(state, command, stats)
            if t0 > cpu_deadline_s:
                termination = Termination.CPU_BUDGET
                rows.add(state, command, stats)
                break
        if step % steps_per_log == 0:
            rows.add(state, command, stats)
            if rows.may_reach_goal() and rows.goal_reached():
                termination = Termination.GOAL_REACHED
                break
        if step >= max_steps:
            break
        # Advance to the next event: a control step, a log row or the time-out.
        n_steps = min(steps_per_control - step % steps_per_control, steps_per_log - step % steps_per_log,
                      max_steps - step)
        t0 = clock()
        state = advance(plant, command, n_steps)
        plant_s += clock() - t0
        step += n_steps
        if plant.termination is not None:
            termination = plant.termination
            rows.add(state, command, stats)
            break
    return _flight_log(rows, control_rows, termination, controller, plant, reference, steps_per_control,
                       steps_per_log, tic, state.position_m, goal_radius_m, terrain, (plant_s, controller_s))


def _flight_log(rows: LogRows, control_rows, termination, controller, plant, reference, steps_per_control,
                steps_per_log, tic, final_position_m, goal_radius_m, terrain: HeightField | None = None, busy_s=(0.0, 0.0)) -> FlightLog:
    columns = rows.columns()  # the rows still waiting are projected here
    if terrain is not None and len(rows):  # the terrain column: one vectorized query for every row
        heights = terrain.height(columns["x_m"], columns["y_m"])
        columns["terrain_m"] = np.broadcast_to(np.asarray(heights, dtype=float), columns["x_m"].shape)
    step_table = np.array(control_rows, dtype=float).reshape((len(control_rows), len(CONTROLLER_STEP_COLUMNS)))
    steps = {name: step_table[:, i] for i, name in enumerate(CONTROLLER_STEP_COLUMNS)}
    return FlightLog(
        columns=columns, controller_steps=steps, termination=termination,
        controller=getattr(controller, "name", type(controller).__name__),
        controller_rate_hz=1.0 / (steps_per_control * plant.dt_s), plant_dt_s=plant.dt_s,
        log_rate_hz=1.0 / (steps_per_log * plant.dt_s), wall_time_s=time.perf_counter() - tic[0],
        cpu_time_s=time.process_time() - tic[1],
        path_length_m=reference.length_m,
        goal_distance_m=float(np.linalg.norm(np.asarray(final_position_m) - reference.goal_m)),
        goal_radius_m=float(goal_radius_m), plant_cpu_s=float(busy_s[0]), controller_cpu_s=float(busy_s[1]),
    )
