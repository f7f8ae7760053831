"""The controller seam (:class:`flightworthy.protocols.Controller`): ``reset(reference, state0)`` then
``step(state) -> (Command, ControllerStats)``; the per-step statistics and their codes.

Every controller (the NMPC, the L1 baseline, user classes named ``"package.module:Name"``) returns
the same per-step statistics so the flight log and the tracking summary treat them alike.
"""

from __future__ import annotations

from dataclasses import dataclass

# Solver status codes carried by the flight log (numeric so flight.csv stays all-numbers).
STATUS_NOT_APPLICABLE = -1  # closed-form law, no solver
STATUS_SOLVED = 0  # converged
STATUS_ITERATION_LIMIT = 1  # stopped at its iteration limit (always so in real-time iteration)
STATUS_FAILED = 2  # solver failed or returned non-finite values

# Fallback codes.
FALLBACK_NONE = 0
FALLBACK_SHIFTED_PLAN = 1  # the previous optimal plan, shifted to now
FALLBACK_GUIDANCE_LAW = 2  # closed-form L1 + flight-path guidance


@dataclass(frozen=True)
class ControllerStats:
    """What one control step did."""

    status: int  # one of the STATUS_* codes
    iterations: int
    solve_time_s: float
    fallback: int  # one of the FALLBACK_* codes
    detail: str = ""  # the solver's own return status, for diagnostics
    # The solve's CPU time (this thread's): unlike the wall-clock solve_time_s, it leaves out the
    # time the process waited for a core, which dominates the tail of solve_time_s on a busy machine.
    solve_cpu_time_s: float = 0.0
