"""The JSBSim plant: one headless, silent JSBSim flight under the airframe's autopilot.

Build it inside the process that flies it (an FGFDMExec is not picklable); :meth:`reset` creates
a fresh FGFDMExec for every flight, so a failed trim never leaves a half-initialized model behind.
Each step writes the terrain height under the aircraft into JSBSim (so AGL is right) and checks
:func:`aircraft.plant.detect_termination`, because JSBSim has no crash detection of its own.
"""

from __future__ import annotations

import math

from aircraft import jsbsim_adapter as js
from aircraft.airframe import Airframe, load_airframe
from aircraft.autopilot import Autopilot
from aircraft.plant import TURBULENCE_LEVELS, HeightField, Wind, detect_termination
from aircraft.types import AircraftState, Command, InitialCondition, Termination


class JSBSimPlant:
    """:class:`aircraft.plant.Plant` backed by JSBSim.

    ``wind`` is any object with ``speed_mps`` and ``from_rad`` (e.g. :class:`aircraft.plant.Wind`);
    ``turbulence`` one of none/light/moderate/severe (MIL-F-8785C via JSBSim's Milspec model, or
    Tustin with ``turbulence_model="tustin"``). Wind and turbulence start after the trim.
    """

    def __init__(
        self,
        airframe: Airframe | str,
        terrain: HeightField,
        *,
        dt_s: float = 1.0 / 120.0,
        wind: Wind | None = None,
        turbulence: str = "none",
        turbulence_model: str = "milspec",
        reference: js.GeodeticReference = js.GeodeticReference(),
    ):
        if turbulence not in TURBULENCE_LEVELS:
            raise ValueError(f"turbulence must be one of {', '.join(TURBULENCE_LEVELS)}; got {turbulence!r}")
        if turbulence_model not in ("milspec", "tustin"):
            raise ValueError(f"turbulence_model must be 'milspec' or 'tustin'; got {turbulence_model!r}")
        self.airframe = load_airframe(airframe) if isinstance(airframe, str) else airframe
        self.terrain = terrain
        self.dt_s = float(dt_s)
        self.wind = wind
        self.turbulence = turbulence
        self.turbulence_model = turbulence_model
        self.reference = reference
        self.termination: Termination | None = None
        self._x_bounds = getattr(terrain, "x_bounds_m", None)
        self._y_bounds = getattr(terrain, "y_bounds_m", None)
        self._fdm = None
        self._autopilot: Autopilot | None = None
        self.state: AircraftState | None = None

    def _terrain_m(self, x_m: float, y_m: float) -> float:
        return float(self.terrain.height(x_m, y_m))

    def reset(self, initial: InitialCondition, *, seed: int) -> AircraftState:
        """A fresh JSBSim model trimmed at ``initial``; raises :class:`~aircraft.types.TrimError`."""
        self.close()
        af = self.airframe
        fdm = js.create_fdm(af.jsbsim_model, af.model_dir, self.dt_s)
        x, y, z = (float(v) for v in initial.position_m)
        terrain_m = self._terrain_m(x, y)
        js.set_initial_condition(fdm, initial, self.reference, terrain_m)
        if af.lean_mixture_above_m is not None and z + self.reference.alt_m > af.lean_mixture_above_m:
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
        self.termination = None
        self.state = js.read_state(fdm, self.reference, terrain_m)
        return self.state

    def step(self, command: Command) -> AircraftState:
        if self._fdm is None or self._autopilot is None:
            raise RuntimeError("JSBSimPlant.step before reset")
        fdm = self._fdm
        js.write_controls(fdm, self._autopilot.step(command, js.read_measurements(fdm)))
        fdm.run()
        position_m = js.read_position_m(fdm, self.reference)
        x, y, _ = position_m
        terrain_m = self._terrain_m(x, y) if math.isfinite(x) and math.isfinite(y) else math.nan
        js.set_terrain_m(fdm, terrain_m, self.reference)  # AGL follows the map from the next step on
        self.state = js.read_state(fdm, self.reference, terrain_m, position_m)
        self.termination = detect_termination(
            self.state, limits=self.airframe.limits, x_bounds_m=self._x_bounds, y_bounds_m=self._y_bounds
        )
        return self.state

    def close(self) -> None:
        self._fdm = None
        self._autopilot = None
