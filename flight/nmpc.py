"""Path-following NMPC in CasADi: Gauss-Newton SQP (``sqpmethod`` + ``qrqp``), built once per flight.

This is the converged reference (``solver = "sqpmethod"``); the default, ``solver = "rti"``, is the
same problem in real-time iteration on a condensed QP (:mod:`flight.nmpc_rti`), which reuses this
module's reference sampling, warm start and fallbacks. :func:`flight.nmpc_factory.make_nmpc` builds the one
the options ask for; the prediction model both use is :mod:`flight.nmpc_model`.

Prediction model: the airframe's point-mass model (:func:`aircraft.point_mass.point_mass_derivative`,
7 states: position, air course, flight-path angle, airspeed, bank, with the inner loops' identified
first-order lags), discretized by one RK4 step per interval, multiple shooting over ``N`` intervals
of ``dt_s``. Inputs: bank, flight-path-angle and airspeed commands, bounded by the envelope, the
bank bound kept ``bank_margin`` below the envelope's limit because real inner loops overshoot.
With move blocking (``move_blocks``, :func:`flight.nmpc_options.block_lengths`) the stages of a
block share one command (equality rows here, one variable per block in the RTI).

Cost: only squared residuals, so the Gauss-Newton Hessian ``2 J^T J`` is a good, positive
semi-definite approximation (Bock's generalized Gauss-Newton; Diehl et al., "Real-time
optimization and nonlinear model predictive control of processes governed by
differential-algebraic equations", J. Process Control 12(4), 2002, doi:10.1016/S0959-1524(01)00023-3).
CasADi 3.8's ``sqpmethod`` offers only ``exact`` or ``limited-memory`` Hessians, so the
Gauss-Newton Hessian is passed through its ``hess_lag`` option. Residuals per stage:

* lateral and vertical cross-track error of the predicted position against the reference point
  at the predicted arc length (the along-track offset is left free);
* direction error: unit ground velocity minus the path's unit tangent (never wraps);
* bank command minus the coordinated-turn bank of the path's curvature (feed-forward), climb
  command minus the path's flight-path angle, airspeed command minus cruise speed;
* command rates (including the step from the previously applied command);
* optional soft terrain clearance ``z_k >= h_k + clearance - slack_k``, ``slack_k >= 0``, with
  ``h_k`` the terrain height under the reference horizon (parameters: cheap and smooth).

The reference along the horizon is sampled at arc lengths advanced from the aircraft's projection
at its along-path ground speed (cruise airspeed in still air), and passed as parameters.
Warm start: the previous solution shifted by the elapsed time; the measured course is unwrapped
against the prediction so the initial-state constraint never sees a 2 pi jump.
Fallback when a solve fails: the previous plan shifted to now while it lasts, then the L1 law.
"""

from __future__ import annotations

import copy
import math
import time

import casadi as ca
import numpy as np

from aircraft.point_mass import GRAVITY_MPS2, N_COMMANDS, N_STATES, InnerLoopLags
from aircraft.types import AircraftState, Command, Envelope
from flight.controller import (
    FALLBACK_GUIDANCE_LAW,
    FALLBACK_NONE,
    FALLBACK_SHIFTED_PLAN,
    STATUS_FAILED,
    STATUS_ITERATION_LIMIT,
    STATUS_SOLVED,
    ControllerStats,
)
from flight.energy import CommandBounds, command_bounds
from flight.l1 import L1Options, l1_command
from flight.nmpc_model import STAGE_PARAMS, interval, unit_ground_velocity
from flight.nmpc_options import NMPCOptions, block_lengths, nmpc_options
from flight.reference import Reference
from flightworthy.protocols import HeightField

QP_MAX_ITER = 200  # qrqp iterations per QP (it needs tens here; its default of 1000 lets a bad QP run long)
class _Problem:
    """The NLP, its Gauss-Newton Hessian and two solvers (normal, and max_iter = 0 for injected failures)."""

    def __init__(self, lags: InnerLoopLags, envelope: Envelope, o: NMPCOptions):
        N, nx, nu = o.horizon_steps, N_STATES, N_COMMANDS
        self.N = N
        X = ca.SX.sym("X", nx, N + 1)
        U = ca.SX.sym("U", nu, N)
        S = ca.SX.sym("S", N) if o.terrain_clearance_m is not None else ca.SX.sym("S", 0)
        x0 = ca.SX.sym("x0", nx)
        wind = ca.SX.sym("wind", 3)
        u_prev = ca.SX.sym("u_prev", nu)
        v_ref = ca.SX.sym("v_ref")
        stage = ca.SX.sym("stage", STAGE_PARAMS, N)
        p = ca.vertcat(x0, wind, u_prev, v_ref, ca.vec(stage))

        xs, us = ca.SX.sym("xs", nx), ca.SX.sym("us", nu)
        step = interval([xs[i] for i in range(nx)], [us[i] for i in range(nu)], [wind[i] for i in range(3)],
                         lags, o, ca)
        F = ca.Function("F", [xs, us, wind], [ca.vertcat(*step)])

        g = [X[:, 0] - x0]
        res = []
        for k in range(N):
            g.append(X[:, k + 1] - F(X[:, k], U[:, k], wind))
            r_k, t_k = stage[0:3, k], stage[3:6, k]
            phi_ff, gamma_ref, h_k = stage[6, k], stage[7, k], stage[8, k]
            x_next = X[:, k + 1]
            e = x_next[0:3] - r_k
            th = ca.sqrt(t_k[0] ** 2 + t_k[1] ** 2 + 1e-9)
            lateral = (-t_k[1] * e[0] + t_k[0] * e[1]) / th
            res += [o.w_lateral_per_m * lateral, o.w_vertical_per_m * e[2]]
            res.append(o.w_direction * (unit_ground_velocity(x_next, wind) - t_k))
            res += [o.w_bank_feedforward_per_rad * (U[0, k] - phi_ff),
                    o.w_flight_path_per_rad * (U[1, k] - gamma_ref),
                    o.w_airspeed_per_mps * (U[2, k] - v_ref)]
            du = (U[:, k] - (u_prev if k == 0 else U[:, k - 1])) / o.dt_s
            res += [o.w_bank_rate_s_per_rad * du[0], o.w_flight_path_rate_s_per_rad * du[1],
                    o.w_airspeed_rate_s_per_mps * du[2]]
            if o.terrain_clearance_m is not None:
                g.append(x_next[2] - h_k - o.terrain_clearance_m + S[k])
                res.append(o.w_terrain_slack_per_m * S[k])
        # Move blocking: a stage inside a block flies the command of the stage before (equality rows
        # after the others, so the terrain rows keep their places).
        starts = set(np.cumsum((0,) + block_lengths(o)[:-1]).tolist())
        g += [U[:, k] - U[:, k - 1] for k in range(1, N) if k not in starts]
        w = ca.vertcat(ca.vec(X), ca.vec(U), S)
        r = ca.vertcat(*res)
        f = ca.sumsqr(r)
        g = ca.vertcat(*g)
        self.n_w, self.n_g = w.numel(), g.numel()
        self.n_x_vars, self.n_u_vars = nx * (N + 1), nu * N

        # Gauss-Newton Hessian of the Lagrangian: 2 lam_f J^T J (constraint curvature dropped).
        lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
        J = ca.jacobian(r, w)
        hess = ca.Function("hess_gn", [w, p, lam_f, lam_g], [2.0 * lam_f * ca.mtimes(J.T, J)])
        nlp = {"x": w, "p": p, "f": f, "g": g}
        # bounded QP iterations: a QP that cycles ends as a failed solve instead of running on
        qp_opts = {"print_iter": False, "print_header": False, "print_info": False, "error_on_fail": False,
                   "max_iter": QP_MAX_ITER}
        base = {"qpsol": "qrqp", "qpsol_options": qp_opts, "hess_lag": hess, "print_header": False,
                "print_iteration": False, "print_status": False, "print_time": False,
                "tol_pr": o.tolerance_primal, "tol_du": o.tolerance_dual, "error_on_fail": False,
                "calc_lam_p": False}  # parameter sensitivities are never used: skip their extra Jacobian
        max_iter = 1 if o.real_time_iteration else o.max_iter
        if o.real_time_iteration:
            base["max_iter_ls"] = 0
        self.solver = ca.nlpsol("nmpc", "sqpmethod", nlp, {**base, "max_iter": max_iter})
        # The max_iter = 0 solver only serves injected failures (tests): built on first use, since
        # building an sqpmethod costs about a quarter of a second.
        self._failing_args = (nlp, {**base, "max_iter": 0})
        self._failing_solver = None
        self.F = F

        bank_bound = envelope.max_bank_rad - o.bank_margin_rad
        if bank_bound <= 0:
            raise ValueError(f"NMPC option bank_margin ({math.degrees(o.bank_margin_rad):g} deg) leaves no bank below the "
                             f"airframe's limit ({math.degrees(envelope.max_bank_rad):g} deg)")
        lbu = np.array([-bank_bound, -envelope.max_descent_rad, envelope.min_speed_mps])
        ubu = np.array([bank_bound, envelope.max_climb_rad, envelope.max_speed_mps])
        lbx = np.full((nx, N + 1), -np.inf)
        ubx = np.full((nx, N + 1), np.inf)
        lbx[5], ubx[5] = 0.5 * envelope.min_speed_mps, 2.0 * envelope.max_speed_mps
        lbx[6], ubx[6] = -1.3, 1.3  # bank states: keep tan() away from its pole
        n_s = S.numel()
        self.lbw = np.concatenate([lbx.ravel(order="F"), np.tile(lbu, N), np.zeros(n_s)])
        self.ubw = np.concatenate([ubx.ravel(order="F"), np.tile(ubu, N), np.full(n_s, np.inf)])
        self.lbu, self.ubu = lbu, ubu
        lbg = np.zeros(self.n_g)
        ubg = np.zeros(self.n_g)
        if n_s:  # terrain rows are inequalities (>= 0); they are every (nx + 1)-th row after x0
            rows = nx + np.arange(N) * (nx + 1) + nx
            ubg[rows] = np.inf
        self.lbg, self.ubg = lbg, ubg
        self.solver = _BufferedSolver(self.solver, self)

    @property
    def failing_solver(self) -> _BufferedSolver:
        if self._failing_solver is None:
            nlp, opts = self._failing_args
            self._failing_solver = _BufferedSolver(ca.nlpsol("nmpc_fail", "sqpmethod", nlp, opts), self)
        return self._failing_solver

    def split(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        X = w[: self.n_x_vars].reshape((N_STATES, self.N + 1), order="F")
        U = w[self.n_x_vars: self.n_x_vars + self.n_u_vars].reshape((N_COMMANDS, self.N), order="F")
        return X, U


class _BufferedSolver:
    """An ``nlpsol`` called through CasADi's function buffer, on persistent numpy arrays.

    ``solver(**args)`` converts every numpy input to a DM and every output back, about 50 µs per
    vector of this problem's size, a tenth of a real-time-iteration solve; the buffer reads the
    inputs from and writes the outputs into these arrays in place. The same solver, the same
    numbers.
    """

    def __init__(self, solver, problem: _Problem):
        self._setup(solver, {"lbx": problem.lbw, "ubx": problem.ubw, "lbg": problem.lbg, "ubg": problem.ubg})

    def __deepcopy__(self, memo) -> _BufferedSolver:
        # the buffer itself cannot be copied: a copy gets its own, on its own arrays
        twin = _BufferedSolver.__new__(_BufferedSolver)
        twin._setup(copy.deepcopy(self.solver, memo),  # noqa: SLF001 (its own class: a twin set up on its own arrays)
                    {name: self.inputs[name] for name in ("lbx", "ubx", "lbg", "ubg")})
        return twin

    def _setup(self, solver, bounds: dict) -> None:
        self.solver = solver
        self._buffer, self._evaluate = solver.buffer()
        self.inputs = {name: np.zeros(solver.nnz_in(i)) for i, name in enumerate(solver.name_in())}
        self.outputs = {name: np.zeros(solver.nnz_out(i)) for i, name in enumerate(solver.name_out())}
        for name, bound in bounds.items():
            self.inputs[name][:] = bound
        for i, name in enumerate(solver.name_in()):
            self._buffer.set_arg(i, memoryview(self.inputs[name]))
        for i, name in enumerate(solver.name_out()):
            self._buffer.set_res(i, memoryview(self.outputs[name]))

    def solve(self, w0: np.ndarray, p: np.ndarray, lam_x0: np.ndarray | None, lam_g0: np.ndarray | None) -> dict:
        """Solve from ``w0`` with parameters ``p`` (multipliers 0 when None); copies of x, lam_x, lam_g and the stats."""
        inputs, outputs = self.inputs, self.outputs
        inputs["x0"][:] = w0
        inputs["p"][:] = p
        inputs["lam_x0"][:] = 0.0 if lam_x0 is None else lam_x0
        inputs["lam_g0"][:] = 0.0 if lam_g0 is None else lam_g0
        self._evaluate()
        return {"x": outputs["x"].copy(), "lam_x": outputs["lam_x"].copy(), "lam_g": outputs["lam_g"].copy(),
                "stats": self._buffer.stats()}


class NMPCController:
    """The NMPC behind the controller interface (see the module docstring)."""

    name = "nmpc"

    def __init__(self, envelope: Envelope, lags: InnerLoopLags, options: dict | NMPCOptions | None = None, *,
                 wind_mps=(0.0, 0.0, 0.0), terrain: HeightField | None = None, l1_options: L1Options | None = None, envelope_table=None):
        self.envelope = envelope
        self.envelope_table = envelope_table  # the envelope by altitude: command bounds where it flies
        self.lags = lags
        self.options = options if isinstance(options, NMPCOptions) else nmpc_options(options)
        self.wind_mps = np.asarray(wind_mps, dtype=float).reshape(3)
        self._wind = self.wind_mps.tolist()
        self.terrain = terrain
        if self.options.terrain_clearance_m is not None and terrain is None:
            raise ValueError("terrain_clearance_m needs a terrain (an object with height(x, y))")
        self.l1_options = l1_options or L1Options()
        self._stage_index = np.arange(1, self.options.horizon_steps + 1, dtype=float)
        self._node_index = np.arange(self.options.horizon_steps + 1)
        self._wind_speed_mps = float(np.linalg.norm(self.wind_mps))
        self._reference: Reference | None = None
        self._build()

    def _build(self) -> None:
        """The solver and its bounds (the real-time-iteration controller builds its own)."""
        self.problem = _Problem(self.lags, self.envelope, self.options)
        self._bank_bound_rad = float(self.problem.ubu[0])  # the bank command's bound (envelope minus margin)
        u0 = self.problem.n_x_vars  # the commands' entries of the decision vector: per stage (bank, gamma, V)
        self._gamma_index = u0 + 1 + 3 * np.arange(self.options.horizon_steps)
        self._speed_index = self._gamma_index + 1
        self._lbu, self._ubu = self.problem.lbu.copy(), self.problem.ubu.copy()

    # -- interface ---------------------------------------------------------------------------
    def reset(self, reference: Reference, state0: AircraftState) -> None:
        self._reference = reference
        self._s_m = reference.project(state0.position_m).s_m
        self._plan_X: np.ndarray | None = None  # last successful plan
        self._plan_course = None  # its course at the nodes (the unwrap of the measured course)
        self._plan_U: np.ndarray | None = None
        self._plan_t_s = 0.0
        self._w = None
        self._lam_x = None
        self._lam_g = None
        self._u_prev = np.array([0.0, state0.flight_path_rad, state0.airspeed_mps])
        self._steps = 0

    def step(self, state: AircraftState) -> tuple[Command, ControllerStats]:
        o, pb = self.options, self.problem
        window = 4.0 * max(state.ground_speed_mps, 1.0) + 50.0
        self._s_m = self._reference.project(state.position_m, self._s_m, window).s_m
        x0 = self._measured_state(state)
        bounds = command_bounds(self.envelope, state, float(self._reference.at(self._s_m).flight_path_rad), self.envelope_table)
        params = self._parameters(x0, state, bounds.flight_speed_mps)
        w0 = self._warm_start(x0, state.t_s, params)
        solver = pb.failing_solver if self._steps in o.inject_failure_steps else pb.solver
        self._set_command_bounds(solver, bounds)
        self._steps += 1
        tic, tic_cpu = time.perf_counter(), time.thread_time()
        try:
            sol = solver.solve(w0, params, self._lam_x, self._lam_g)
            w, stats = sol["x"], sol["stats"]
        except RuntimeError as error:  # a solver that throws is a failed solve too
            stats, w, sol = {"return_status": f"exception: {error}", "iter_count": 0, "success": False}, None, None
        solve_time_s, solve_cpu_s = time.perf_counter() - tic, time.thread_time() - tic_cpu
        status = self._classify(stats, w)
        iterations = int(stats.get("iter_count", 0))
        detail = str(stats.get("return_status", ""))
        if status != STATUS_FAILED and solve_time_s > o.max_solve_time_s:
            status, detail = STATUS_FAILED, f"solve took {solve_time_s:.3g} s > max_solve_time_s {o.max_solve_time_s:g} s"
        if status != STATUS_FAILED:
            self._w = w
            self._lam_x = sol["lam_x"]  # the next solve's multiplier warm start
            self._lam_g = sol["lam_g"]
            self._plan_X, self._plan_U = pb.split(w)
            self._plan_course = self._plan_X[3]
            self._plan_t_s = state.t_s
            u = np.clip(self._plan_U[:, 0], self._lbu, self._ubu)
            fallback = FALLBACK_NONE
        else:
            u, fallback = self._fallback(state)
        self._u_prev = u
        command = Command(bank_rad=float(u[0]), flight_path_rad=float(u[1]), airspeed_mps=float(u[2]))
        return command, ControllerStats(status, iterations, solve_time_s, fallback, detail, solve_cpu_s)

    # -- pieces ------------------------------------------------------------------------------
    def _set_command_bounds(self, solver: _BufferedSolver, bounds: CommandBounds) -> None:
        """This step's flight-path and airspeed command bounds, over the whole horizon, in place."""
        self._lbu[1], self._ubu[1] = bounds.min_flight_path_rad, bounds.max_flight_path_rad
        self._lbu[2], self._ubu[2] = bounds.min_airspeed_mps, bounds.max_airspeed_mps
        lbx, ubx = solver.inputs["lbx"], solver.inputs["ubx"]
        lbx[self._gamma_index], ubx[self._gamma_index] = self._lbu[1], self._ubu[1]
        lbx[self._speed_index], ubx[self._speed_index] = self._lbu[2], self._ubu[2]

    def _classify(self, stats: dict, w) -> int:
        if w is None or not np.all(np.isfinite(w)):
            return STATUS_FAILED
        if stats.get("success", False):
            return STATUS_SOLVED
        # An iteration limit after at least one full SQP step is an acceptable (RTI-style) iterate.
        if stats.get("return_status") == "Maximum_Iterations_Exceeded" and stats.get("iter_count", 0) >= 1:
            return STATUS_ITERATION_LIMIT
        return STATUS_FAILED

    def _fallback(self, state: AircraftState) -> tuple[np.ndarray, int]:
        if self._plan_U is not None:
            k = int((state.t_s - self._plan_t_s) / self.options.dt_s + 1e-9)
            if k < self.problem.N:
                return np.array(self._plan_U[:, k]), FALLBACK_SHIFTED_PLAN
        command = l1_command(self._reference, state, self._s_m, self.envelope, self.l1_options, self.envelope_table)
        return np.array([command.bank_rad, command.flight_path_rad, command.airspeed_mps]), FALLBACK_GUIDANCE_LAW

    def _measured_state(self, state: AircraftState) -> np.ndarray:
        return np.array(self._measured_values(state))

    _horizontal_norm = staticmethod(math.hypot)  # the airspeed's horizontal part from its x and y

    def _measured_values(self, state: AircraftState) -> list:
        """The measured state (position, course unwrapped against the last plan, flight-path angle, airspeed, bank)."""
        # Plain floats: this runs at every control step, where numpy on 3-vectors costs more.
        (vx, vy, vz), (wx, wy, wz) = state.velocity_mps.tolist(), self._wind
        ax, ay, az = vx - wx, vy - wy, vz - wz
        chi = math.atan2(ay, ax)
        gamma = math.atan2(az, self._horizontal_norm(ax, ay))
        course = self._plan_course
        if course is not None:  # unwrap against the prediction for now (its course only)
            tau = (state.t_s - self._plan_t_s) / self.options.dt_s
            i = min(int(tau), self.problem.N - 1)
            chi_pred = course[i] + min(tau - i, 1.0) * (course[i + 1] - course[i])
            chi += 2.0 * math.pi * round((chi_pred - chi) / (2.0 * math.pi))
        x, y, z = state.position_m.tolist()
        return [x, y, z, chi, gamma, max(state.airspeed_mps, 1.0), state.roll_rad]

    def _parameters(self, x0: np.ndarray, state: AircraftState, cruise: float) -> np.ndarray:
        """The solver's parameters; ``cruise`` is the airspeed to fly here (``CommandBounds.flight_speed_mps``)."""
        o, N = self.options, self.problem.N
        ref_now = self._reference.at(self._s_m)
        along = float(np.dot(state.velocity_mps, ref_now.tangent))
        along = min(max(along, 0.5 * cruise), 1.5 * cruise + self._wind_speed_mps)
        s = self._s_m + along * o.dt_s * self._stage_index
        ref = self._reference.at(s)
        stage = np.empty((N, STAGE_PARAMS))  # row k: stage k's parameters (the problem's layout)
        # Past the end of the path the reference continues straight along the last tangent.
        beyond = np.maximum(s - self._reference.length_m, 0.0)
        np.multiply(beyond[:, None], ref.tangent, out=stage[:, 0:3])
        stage[:, 0:3] += ref.position_m
        stage[:, 3:6] = ref.tangent
        # Coordinated-turn bank for the path's horizontal curvature (positive bank turns right).
        phi_ff = -np.arctan(ref.horizontal_curvature_per_m * along * cruise / GRAVITY_MPS2)
        np.minimum(np.maximum(phi_ff, -self._bank_bound_rad), self._bank_bound_rad, out=stage[:, 6])
        stage[:, 7] = ref.flight_path_rad
        if self.terrain is not None and o.terrain_clearance_m is not None:
            stage[:, 8] = np.asarray(self.terrain.height(stage[:, 0], stage[:, 1]), dtype=float).reshape(N)
        else:
            stage[:, 8] = 0.0
        return np.concatenate([x0, self.wind_mps, self._u_prev, (cruise,), stage.ravel()])

    def _warm_start(self, x0: np.ndarray, t_s: float, params: np.ndarray) -> np.ndarray:
        pb, N = self.problem, self.problem.N
        if self._w is None:  # first solve: roll the model out under the feed-forward commands
            stage = params[N_STATES + 7:].reshape((STAGE_PARAMS, N), order="F")
            U = np.vstack([stage[6], stage[7], np.full(N, self.envelope.cruise_speed_mps)])
            X = np.empty((N_STATES, N + 1))
            X[:, 0] = x0
            for k in range(N):
                X[:, k + 1] = interval(list(X[:, k]), list(U[:, k]), list(self.wind_mps), self.lags, self.options)
        else:
            Xp, Up = pb.split(self._w)
            # The previous plan shifted by the elapsed time: linear between its nodes, held at its end
            # (there both indices are N, so the difference is 0).
            tau = max((t_s - self._plan_t_s) / self.options.dt_s, 0.0)  # never before the plan's start
            whole = math.floor(tau)
            lower = np.minimum(whole + self._node_index, N)
            upper = np.minimum(lower + 1, N)
            X = Xp[:, lower] + (tau - whole) * (Xp[:, upper] - Xp[:, lower])
            X[:, 0] = x0
            U = Up[:, np.minimum(math.floor(tau + 1e-9) + self._node_index[:N], N - 1)]
        n_s = pb.n_w - pb.n_x_vars - pb.n_u_vars
        slack = np.zeros(n_s)
        if n_s:
            clearance = X[2, 1:] - params_heights(params, N) - self.options.terrain_clearance_m
            slack = np.maximum(-clearance, 0.0)
        return np.concatenate([X.ravel(order="F"), U.ravel(order="F"), slack])


def params_heights(params: np.ndarray, N: int) -> np.ndarray:
    """Terrain heights along the horizon out of the parameter vector (layout of :class:`_Problem`)."""
    return params[N_STATES + 7:].reshape((STAGE_PARAMS, N), order="F")[8]
