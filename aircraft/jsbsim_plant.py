"""The JSBSim plant: one headless, silent JSBSim flight under the airframe's autopilot.

Build it inside the process that flies it (an FGFDMExec is not picklable); :meth:`reset` creates
a fresh FGFDMExec for every flight, so a failed trim never leaves a half-initialized model behind.
Each step writes the terrain height under the aircraft into JSBSim (so AGL is right) and checks
the rules of :func:`aircraft.plant.detect_termination`, because JSBSim has no crash detection of
its own.

Speed (the closed loop runs it at 120 Hz): properties are read and written through pre-bound
property nodes (:class:`aircraft.jsbsim_adapter.FastIO`), the autopilot runs on plain floats,
the terrain under the aircraft comes from :class:`aircraft.plant.TerrainUnder` (exact near the
ground, a local plane refreshed every ``terrain_refresh_m`` elsewhere), and :meth:`advance` runs
many steps without building an :class:`~aircraft.types.AircraftState` for each.

Mixture: a piston airframe with ``lean_mixture_above_m`` flies lean above that altitude and rich
below it, switched as the aircraft crosses it (written only at a crossing), by the same rule the
envelope sweep trims with, so the envelope table holds along a climb (the c172p trimmed rich at
2.5 km climbs 1.9 deg at cruise, lean 6.1 deg; rich at 3 km it does not hold level flight).
"""

from __future__ import annotations

import math

from aircraft import jsbsim_adapter as js
from aircraft.airframe import Airframe, load_airframe
from aircraft.autopilot import Autopilot
from aircraft.plant import TURBULENCE_LEVELS, TerrainUnder, Wind, termination_of
from aircraft.types import AircraftState, Command, InitialCondition, Termination
from flightworthy.protocols import HeightField

DEFAULT_RATE_HZ = 120.0
# Airframes whose 60 s manoeuvring flight at 60 Hz stays within 1 m of the same flight at 120 Hz
# (docs/performance.md#plant-rate; the c172p drifts 2.3 m at 60 Hz, 0.38 m at 120 against 240 Hz).
RATE_HZ = {"aerosonde": 60.0}


def plant_rate_hz(airframe_name: str) -> float:
    """The JSBSim rate an airframe flies at by default: the slowest measured to agree within 1 m."""
    return RATE_HZ.get(airframe_name, DEFAULT_RATE_HZ)


class JSBSimPlant:
    """:class:`aircraft.plant.Plant` backed by JSBSim.

    ``wind`` is any object with ``speed_mps`` and ``from_rad`` (e.g. :class:`aircraft.plant.Wind`);
    ``turbulence`` one of none/light/moderate/severe (MIL-F-8785C via JSBSim's Milspec model, or
    Tustin with ``turbulence_model="tustin"``). Wind and turbulence start after the trim; the wind's
    direction is from true north (JSBSim's), whatever the map's grid. ``reference`` places the ENU
    frame on Earth (:class:`aircraft.jsbsim_adapter.GeodeticFrame`; a map's own frame, or a tangent
    plane at JSBSim's default point).
    ``dt_s`` defaults to the airframe's rate (:func:`plant_rate_hz`).
    """

    def __init__(
        self,
        airframe: Airframe | str,
        terrain: HeightField,
        *,
        dt_s: float | None = None,
        wind: Wind | None = None,
        turbulence: str = "none",
        turbulence_model: str = "milspec",
        reference: js.GeodeticFrame = js.GeodeticReference(),
        terrain_refresh_m: float = 5.0,
    ):
        if turbulence not in TURBULENCE_LEVELS:
            raise ValueError(f"turbulence must be one of {', '.join(TURBULENCE_LEVELS)}; got {turbulence!r}")
        if turbulence_model not in ("milspec", "tustin"):
            raise ValueError(f"turbulence_model must be 'milspec' or 'tustin'; got {turbulence_model!r}")
        self.airframe = load_airframe(airframe) if isinstance(airframe, str) else airframe
        self.terrain = terrain
        self.dt_s = 1.0 / plant_rate_hz(self.airframe.name) if dt_s is None else float(dt_s)
        self.wind = wind
        self.turbulence = turbulence
        self.turbulence_model = turbulence_model
        self.reference = reference
        self.terrain_refresh_m = float(terrain_refresh_m)
        self.termination: Termination | None = None
        self._x_bounds = getattr(terrain, "x_bounds_m", None)
        self._y_bounds = getattr(terrain, "y_bounds_m", None)
        self._fdm = None
        self._autopilot: Autopilot | None = None
        self.state: AircraftState | None = None

    def reset(self, initial: InitialCondition, *, seed: int) -> AircraftState:
        """A fresh JSBSim model trimmed at ``initial``; raises :class:`~aircraft.types.TrimError`."""
        self.close()
        af = self.airframe
        fdm = js.create_fdm(af.jsbsim_model, af.model_dir, self.dt_s)
        x, y, z = (float(v) for v in initial.position_m)
        self._under = TerrainUnder(self.terrain, refresh_m=self.terrain_refresh_m)
        terrain_m = self._under.exact_height(x, y)
        js.set_initial_condition(fdm, initial, self.reference, terrain_m)
        self._rich_mixture = js.get_mixture(fdm)
        self._lean_above_z_m = math.inf if af.lean_mixture_above_m is None else af.lean_mixture_above_m - self.reference.alt_m
        self._leaned = z > self._lean_above_z_m
        if self._leaned:
            js.set_mixture(fdm, af.lean_mixture)
        self._fdm = fdm
        js.trim(
            fdm,
            f"at {initial.airspeed_mps:.1f} m/s, flight path {math.degrees(initial.flight_path_rad):.1f} deg, "
            f"altitude {z:.0f} m",
        )
        # Wind, turbulence and seeds after the trim: run_ic/do_trim reset the wind.
        js.set_seed(fdm, seed)
        if self.wind is not None and self.wind.speed_mps != 0.0:
            east, north = Wind(float(self.wind.speed_mps), float(self.wind.from_rad)).east_north_mps
            js.set_wind(fdm, east, north)
        js.set_turbulence(fdm, self.turbulence, model=self.turbulence_model)
        self._autopilot = Autopilot(af.autopilot, af.envelope, self.dt_s, js.read_controls(fdm))
        self._io = js.FastIO(fdm, self.reference)
        self._values = self._io.read()
        self._terrain_now_m = terrain_m
        self._terrain_written_m = math.nan  # the height last written into JSBSim (NaN: none yet)
        self.termination = None
        self.state = js.read_state(fdm, self.reference, terrain_m)
        return self.state

    def step(self, command: Command) -> AircraftState:
        """One ``dt_s`` with ``command``; the new state (``termination`` set on a terminal condition)."""
        return self.advance(command, 1)

    def advance(self, command: Command, n_steps: int) -> AircraftState:
        """Up to ``n_steps`` steps holding ``command``, stopping at the first terminal condition; the last state.

        The same as calling :meth:`step` ``n_steps`` times, without a state object per step.
        """
        if self._fdm is None or self._autopilot is None:
            raise RuntimeError("JSBSimPlant.step before reset")
        fdm, io, autopilot, under = self._fdm, self._io, self._autopilot, self._under
        c = autopilot.clamp(command)
        bank_cmd, gamma_cmd, speed_cmd = c.bank_rad, c.flight_path_rad, c.airspeed_mps
        limits, x_bounds, y_bounds = self.airframe.limits, self._x_bounds, self._y_bounds
        set_aileron, set_elevator, set_rudder, set_throttle = io.set_aileron, io.set_elevator, io.set_rudder, io.set_throttle
        read, height, step_values, run = io.read, under.height, autopilot.step_values, fdm.run
        values, terrain_m, termination, written_m = self._values, self._terrain_now_m, None, self._terrain_written_m
        lean_above_z_m, leaned = self._lean_above_z_m, self._leaned
        (x, y, z, vx, vy, vz, roll, pitch, yaw, airspeed, gamma, alpha, beta, p, q, r) = values
        for _ in range(max(1, int(n_steps))):
            aileron, elevator, rudder, throttle = step_values(
                bank_cmd, gamma_cmd, speed_cmd, roll, pitch, gamma, airspeed, alpha, beta, p, q, r)
            set_aileron(aileron)
            set_elevator(elevator)
            set_rudder(rudder)
            set_throttle(throttle)
            run()
            values = read()
            (x, y, z, vx, vy, vz, roll, pitch, yaw, airspeed, gamma, alpha, beta, p, q, r) = values
            terrain_m = height(x, y, z)
            if terrain_m != written_m:  # AGL follows the map from the next step on (flat ground: written once)
                io.set_terrain_m(terrain_m)
                written_m = terrain_m
            if (z > lean_above_z_m) != leaned:
                leaned = not leaned
                js.set_mixture(fdm, self.airframe.lean_mixture if leaned else self._rich_mixture)
            termination = termination_of(x, y, z, x + y + z + roll + pitch + yaw + airspeed + vx + vy + vz, terrain_m,
                                         airspeed, roll, pitch, limits=limits, x_bounds_m=x_bounds, y_bounds_m=y_bounds)
            if termination is not None:
                break
        self._values, self._terrain_now_m, self.termination, self._leaned = values, terrain_m, termination, leaned
        self._terrain_written_m = written_m
        self.state = AircraftState(t_s=fdm.get_sim_time(), position_m=(x, y, z), velocity_mps=(vx, vy, vz),
                                   roll_rad=roll, pitch_rad=pitch, yaw_rad=yaw, airspeed_mps=airspeed,
                                   terrain_m=terrain_m, wind_mps=io.wind_mps(x, y, z))
        return self.state

    @property
    def mixture(self) -> float | None:
        """The mixture command now (None before :meth:`reset`); meaningless for an electric model."""
        return None if self._fdm is None else js.get_mixture(self._fdm)

    def close(self) -> None:
        self._fdm = None
        self._autopilot = None
        self._io = None
