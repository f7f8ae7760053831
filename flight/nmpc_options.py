"""The NMPC's options (:class:`NMPCOptions`) and their reading from a mapping, apart from the solver.

Kept out of :mod:`flight.nmpc` so that scenario files can validate ``[controller] options`` when
they are loaded without importing CasADi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flightworthy.settings import settings_from_mapping

SOLVERS = ("rti", "sqpmethod")
QP_SOLVERS = ("daqp", "qpoases", "osqp", "proxqp", "qrqp")
MAX_HORIZON_STEPS = 200  # a 200-stage QP takes tens of ms here; longer horizons would not run in real time


@dataclass(frozen=True)
class NMPCOptions:
    """NMPC settings; weights are inverse scales of the residuals (1 / acceptable size)."""

    # 15 x 0.4 s with 2 RK4 sub-steps: the 6 s horizon of 30 x 0.2 s at half the QP size
    # (docs/flight.md#tracking-accuracy: the same accuracy; docs/performance.md: the speed)
    horizon_steps: int = 15
    dt_s: float = 0.4
    rk4_substeps: int = 2  # RK4 steps per shooting interval (longer intervals stay accurate)
    # Move blocking: the commands are held over this many blocks of stages (the first blocks one
    # stage each, the later ones longer, :func:`block_lengths`); 0 (or >= horizon_steps): one command
    # per stage. 8 blocks: 24 QP variables instead of 45, the same accuracy (docs/flight.md)
    move_blocks: int = 8
    bank_margin_rad: float = math.radians(5.0)
    w_lateral_per_m: float = 1.0
    w_vertical_per_m: float = 1.0
    w_direction: float = 10.0
    w_bank_feedforward_per_rad: float = 1.0
    w_flight_path_per_rad: float = 1.0
    w_airspeed_per_mps: float = 0.5
    w_bank_rate_s_per_rad: float = 2.0
    w_flight_path_rate_s_per_rad: float = 4.0
    w_airspeed_rate_s_per_mps: float = 0.5
    terrain_clearance_m: float | None = None  # None: no terrain constraint
    w_terrain_slack_per_m: float = 10.0
    real_time_iteration: bool = False  # sqpmethod: one SQP iteration per control step (the RTI solver always is)
    max_iter: int = 10
    tolerance_primal: float = 1e-4  # constraint violation (m, rad, m/s)
    tolerance_dual: float = 1e-2  # Lagrangian gradient; residuals are scaled to ~1, so 1e-2 is tight
    inject_failure_steps: tuple[int, ...] = ()  # control steps solved with max_iter = 0 (tests)
    # "rti": one condensed Gauss-Newton QP per step (flight.nmpc_rti); "sqpmethod": the converged reference
    solver: str = "rti"
    qp_solver: str = "daqp"  # the RTI's CasADi conic: daqp, qpoases, osqp, proxqp or qrqp
    compile: bool = True  # RTI: compile the QP data with the system C compiler when there is one
    second_iteration_bank_rad: float = math.inf  # RTI: a second iteration when the first moves a bank command more
    max_solve_time_s: float = 0.5  # a solve that takes longer counts as failed (its fallback flies)

    def __post_init__(self) -> None:
        if not 0 <= self.move_blocks <= MAX_HORIZON_STEPS:
            raise ValueError(f"NMPC option move_blocks must be an integer in [0, {MAX_HORIZON_STEPS}], got {self.move_blocks}")
        for key in ("horizon_steps", "rk4_substeps", "max_iter"):
            if getattr(self, key) < 1:
                raise ValueError(f"NMPC option {key} must be an integer >= 1, got {getattr(self, key)}")
        # bounds from the machine: one solve must stay a fraction of a control period
        for key, most in (("horizon_steps", MAX_HORIZON_STEPS), ("rk4_substeps", 20), ("max_iter", 1000)):
            if getattr(self, key) > most:
                raise ValueError(f"NMPC option {key} must be at most {most}, got {getattr(self, key)}")
        if self.solver not in SOLVERS:
            raise ValueError(f"NMPC option solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}")
        if self.qp_solver not in QP_SOLVERS:
            raise ValueError(f"NMPC option qp_solver must be one of {', '.join(QP_SOLVERS)}, got {self.qp_solver!r}")
        for key in ("max_solve_time_s", "second_iteration_bank_rad"):
            if not getattr(self, key) > 0:
                raise ValueError(f"NMPC option {key} must be > 0, got {getattr(self, key)}")
        if not self.dt_s > 0:
            raise ValueError(f"NMPC option dt_s must be > 0, got {self.dt_s}")
        for key in ("tolerance_primal", "tolerance_dual"):
            if not getattr(self, key) > 0:
                raise ValueError(f"NMPC option {key} must be > 0, got {getattr(self, key)}")
        weights = [f for f in self.__dataclass_fields__ if f.startswith("w_")]
        negative = [key for key in weights if not getattr(self, key) >= 0]
        if negative:
            raise ValueError(f"NMPC option {negative[0]} must be >= 0, got {getattr(self, negative[0])}")
        if not 0 <= self.bank_margin_rad < math.pi / 2:
            raise ValueError(f"NMPC option bank_margin must be in [0, 90) deg, got {math.degrees(self.bank_margin_rad):g} deg")


def block_lengths(o: NMPCOptions) -> tuple[int, ...]:
    """Stages per command block (they sum to ``horizon_steps``; all ones without move blocking).

    Move blocking (Cagienard, Grieder, Kerrigan & Morari, "Move blocking strategies in receding
    horizon control", J. Process Control 17(6), 2007, doi:10.1016/j.jprocont.2007.01.001): the
    first half of the blocks are single stages, where the first command is decided; the remaining
    stages are shared evenly by the other blocks, the longer ones last. At most ``horizon_steps`` blocks.
    """
    N = o.horizon_steps
    blocks = o.move_blocks if 0 < o.move_blocks < N else N
    singles = blocks // 2
    rest, later = N - singles, blocks - singles  # later >= 1
    base, extra = divmod(rest, later)
    return (1,) * singles + (base,) * (later - extra) + (base + 1,) * extra


def nmpc_options(options: dict | None = None) -> NMPCOptions:
    """Options from a mapping with :class:`NMPCOptions` keys (``bank_margin_deg`` accepted in degrees).

    Read by the project's one settings engine: every problem at once in a ``SettingsError`` (a
    ``ValueError``); ``"false"`` is not a boolean and ``2.7`` not an integer.
    """
    return settings_from_mapping(NMPCOptions, options, section="nmpc")
