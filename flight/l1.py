"""L1 nonlinear path-following guidance with a flight-path-angle law for the vertical path.

Lateral: Park, Deyst & How, "A New Nonlinear Guidance Logic for Trajectory Tracking", AIAA GNC
2004, doi:10.2514/6.2004-4900. A reference point is chosen on the path at distance ``L1`` ahead
of the aircraft; the lateral acceleration command is ``a = 2 V^2 sin(eta) / L1`` with ``eta`` the
angle from the ground velocity to the line of sight to that point; the bank command is the
coordinated-turn bank for it. Park et al. show that, linearized about a straight path, the law
is a PD loop with damping 1/sqrt(2) and natural frequency sqrt(2) V / L1. Like ArduPilot's
``AP_L1_Control`` we pick ``L1 = damping * period * V / pi`` from a period and damping.

Vertical: ``gamma_c = gamma_path + atan(-dz / (T_h V))`` (first-order convergence of the height
error with time constant ``T_h``), clipped to the envelope. Airspeed: the cruise speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aircraft.point_mass import GRAVITY_MPS2
from aircraft.types import AircraftState, Command, Envelope
from flight.controller import FALLBACK_NONE, STATUS_NOT_APPLICABLE, ControllerStats
from flight.energy import command_bounds
from flight.reference import Reference
from flightworthy.settings import settings_from_mapping


@dataclass(frozen=True)
class L1Options:
    """L1 parameters (validated by :func:`l1_options`)."""

    period_s: float = 12.0
    damping: float = 0.75
    min_l1_m: float = 10.0
    height_time_constant_s: float = 3.0
    bank_margin_rad: float = math.radians(5.0)

    def __post_init__(self) -> None:
        for key in ("period_s", "damping", "min_l1_m", "height_time_constant_s"):
            if not getattr(self, key) > 0:
                raise ValueError(f"L1 option {key} must be > 0, got {getattr(self, key)}")
        if not 0 <= self.bank_margin_rad < math.pi / 2:
            raise ValueError(f"L1 option bank_margin must be in [0, 90) deg, got {math.degrees(self.bank_margin_rad):g} deg")


def l1_options(options: dict | None = None) -> L1Options:
    """Options from a mapping with keys named like :class:`L1Options` (``bank_margin_deg`` in degrees).

    Read by the project's one settings engine (every problem at once, in a ``ValueError``).
    """
    return settings_from_mapping(L1Options, options, section="l1")


def l1_reference_point(reference: Reference, position_m, s_proj_m: float, l1_m: float) -> np.ndarray:
    """The first path point ahead of ``s_proj`` at horizontal distance >= ``l1_m`` from the aircraft."""
    ds = reference.s_m[1] - reference.s_m[0]
    lo = int(s_proj_m / ds)
    hi = min(len(reference.s_m), lo + int(3.0 * l1_m / ds) + 2)
    chunk = reference.position_m[lo:hi, :2]
    dist = np.hypot(chunk[:, 0] - position_m[0], chunk[:, 1] - position_m[1])
    beyond = np.nonzero(dist >= l1_m)[0]
    if len(beyond) == 0:  # near the end of the path: aim along the final tangent
        end = reference.position_m[-1]
        return end + reference.tangent[-1] * l1_m
    return reference.position_m[lo + beyond[0]]


def l1_command(reference: Reference, state: AircraftState, s_proj_m: float, envelope: Envelope,
               options: L1Options, envelope_table=None) -> Command:
    """The L1 lateral and flight-path guidance command for ``state`` projected at ``s_proj_m``.

    The flight-path and airspeed commands stay within :func:`flight.energy.command_bounds` at the
    aircraft's altitude (``envelope_table``: the airframe's envelope by altitude, if known).
    """
    v = state.velocity_mps
    ground_speed = max(math.hypot(v[0], v[1]), 1.0)
    l1_m = max(options.min_l1_m, options.damping * options.period_s * ground_speed / math.pi)
    target = l1_reference_point(reference, state.position_m, s_proj_m, l1_m)
    los = target[:2] - state.position_m[:2]
    eta = math.atan2(v[0] * los[1] - v[1] * los[0], v[0] * los[0] + v[1] * los[1])
    eta = max(-math.pi / 2, min(math.pi / 2, eta))  # behind the aircraft: turn as hard as allowed
    lateral_accel = 2.0 * ground_speed**2 * math.sin(eta) / l1_m  # positive to the left
    bank_limit = envelope.max_bank_rad - options.bank_margin_rad
    bank = -math.atan(lateral_accel / GRAVITY_MPS2)  # positive bank turns right
    bank = max(-bank_limit, min(bank_limit, bank))
    ref = reference.at(s_proj_m)
    dz = state.position_m[2] - ref.position_m[2]
    gamma = float(ref.flight_path_rad) + math.atan(-dz / (options.height_time_constant_s * max(state.airspeed_mps, 1.0)))
    bounds = command_bounds(envelope, state, float(ref.flight_path_rad), envelope_table)
    gamma = max(bounds.min_flight_path_rad, min(bounds.max_flight_path_rad, gamma))
    return Command(bank_rad=bank, flight_path_rad=gamma, airspeed_mps=bounds.flight_speed_mps)


class L1Controller:
    """L1 lateral guidance + flight-path-angle law behind the controller interface."""

    name = "l1"

    def __init__(self, envelope: Envelope, options: dict | L1Options | None = None, *, wind_mps=None,
                 envelope_table=None):
        self.envelope = envelope
        self.envelope_table = envelope_table
        self.options = options if isinstance(options, L1Options) else l1_options(options)
        if self.options.bank_margin_rad >= envelope.max_bank_rad:
            raise ValueError(f"L1 option bank_margin ({math.degrees(self.options.bank_margin_rad):g} deg) leaves no bank below "
                             f"the airframe's limit ({math.degrees(envelope.max_bank_rad):g} deg)")
        self._reference: Reference | None = None
        self._s_m = 0.0

    def reset(self, reference: Reference, state0: AircraftState) -> None:
        self._reference = reference
        self._s_m = reference.project(state0.position_m).s_m

    def step(self, state: AircraftState) -> tuple[Command, ControllerStats]:
        window = 4.0 * max(state.ground_speed_mps, 1.0) + 50.0
        self._s_m = self._reference.project(state.position_m, self._s_m, window).s_m
        command = l1_command(self._reference, state, self._s_m, self.envelope, self.options, self.envelope_table)
        return command, ControllerStats(STATUS_NOT_APPLICABLE, 0, 0.0, FALLBACK_NONE)
