"""The NMPC in real-time iteration: one condensed Gauss-Newton QP per control step, on a CasADi conic.

The same problem as :mod:`flight.nmpc` (point-mass model with the identified lags, RK4, the
residual cost with curvature feed-forward, command bounds of :func:`flight.energy.command_bounds`,
soft terrain clearance, warm start by shifting, the same fallbacks) solved by the real-time
iteration scheme (Diehl, Bock, Schlöder et al. 2005, doi:10.1007/11427466):
one Gauss-Newton step per control step from the shifted previous solution.

The states are eliminated (condensing, single shooting from the measured state): with the stage
Jacobians ``A_k, B_k`` of the model and ``C_k`` of the state residuals, the Hessian blocks are
``H_ij = B_i^T Phi(j, i)^T W_j B_j`` with ``W_j = Q_j + A_{j+1}^T W_{j+1} A_{j+1}`` (``Q_k = C_k^T C_k``),
a backward recursion in O(N^2) (Frison & Jørgensen, "A fast condensing method for solution of
linear-quadratic control problems", IEEE CDC 2013). With move blocking (``move_blocks``, Cagienard
et al. 2007, doi:10.1016/j.jprocont.2007.01.001) a block's command moves all its stages, so its
Hessian column is the sum of its stages' (one backward sweep per block, :meth:`_CondensedQP._condense`).
The command residuals are linear in the commands, so their Hessian is a constant. Variables: the
command steps ``dU`` (3 per block) and, with terrain clearance, the absolute slacks (N); the only
general constraints are the linearized clearance rows. One SX :class:`casadi.Function` returns every QP input (Hessian,
gradient, constraint matrix and bounds) for the current parameters, written straight into the
arrays the QP solver reads (CasADi's function buffers: only small vectors cross from Python).
It also computes the horizon's stage parameters (unit tangents, the reference continued past the
path's end, bank feed-forward, flight-path angles) from the path table's rows that Python gathers
at the horizon's arc lengths: per step Python samples the path and the solver does the rest.

``compile``: the QP-data function is code-generated and compiled with the system C compiler
(:mod:`flight.codegen`, cached by the hash of its source): 0.05 against 0.32 ms in CasADi's virtual
machine (measured 2026-12-17, docs/performance.md); without a compiler it runs uncompiled, with the same numbers.
The arithmetic around the QP (projection, command bounds, parameters, start commands, the clamped
first command) runs in C too when there is a compiler (:mod:`flight.rti_step`, the same numbers as
the Python code of :meth:`RTIController._prepare` and :meth:`RTIController._finish`).
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from aircraft.point_mass import GRAVITY_MPS2, N_COMMANDS, N_STATES, InnerLoopLags
from aircraft.types import AircraftState, Command, Envelope, EnvelopeTable
from flight import rti_step
from flight.codegen import c_compiler, cache_dir, compiled_function
from flight.controller import FALLBACK_NONE, STATUS_FAILED, STATUS_ITERATION_LIMIT, ControllerStats
from flight.energy import CLIMB_SPEED_MARGIN_MPS, CLIMBING_PLAN_RAD, SLOW_MARGIN_MPS, command_bound_values
from flight.nmpc import NMPCController
from flight.nmpc_model import STAGE_PARAMS, interval, unit_ground_velocity
from flight.nmpc_options import NMPCOptions, block_lengths

_HEAD = N_STATES + 10  # the parameters before the path rows (layout of _CondensedQP)
_INFINITY = 1e20  # "no bound" for the QP solvers (daqp takes finite numbers)
_QP_OPTIONS = {  # per solver: silent, bounded iterations (a solve never hangs), warm start where it has one
    "daqp": {"daqp": {"iter_limit": 200}},
    "qpoases": {"printLevel": "none", "nWSR": 200, "sparse": False},
    "osqp": {"osqp": {"verbose": False, "max_iter": 4000, "eps_abs": 1e-7, "eps_rel": 1e-7}, "warm_start_primal": True},
    "proxqp": {"proxqp": {"max_iter": 1000}, "warm_start_primal": True},
    "qrqp": {"print_iter": False, "print_header": False, "print_info": False, "max_iter": 200},
}


def _stage_functions(lags: InnerLoopLags, o: NMPCOptions):
    """The model over one interval with its Jacobians, and the state residuals with theirs (inlined)."""
    nx, nu = N_STATES, N_COMMANDS
    xs, us, wind, sp = ca.SX.sym("xs", nx), ca.SX.sym("us", nu), ca.SX.sym("wind", 3), ca.SX.sym("sp", 6)
    xn = ca.vertcat(*interval([xs[i] for i in range(nx)], [us[i] for i in range(nu)], [wind[i] for i in range(3)],
                               lags, o, ca))
    inline = {"always_inline": True}
    model = ca.Function("model", [xs, us, wind], [xn, ca.jacobian(xn, xs), ca.jacobian(xn, us)], inline)
    e, t = xs[0:3] - sp[0:3], sp[3:6]
    lateral = (-t[1] * e[0] + t[0] * e[1]) / ca.sqrt(t[0] ** 2 + t[1] ** 2 + 1e-9)
    r = ca.vertcat(o.w_lateral_per_m * lateral, o.w_vertical_per_m * e[2],
                   o.w_direction * (unit_ground_velocity(xs, wind) - t))
    residual = ca.Function("residual", [xs, sp, wind], [r, ca.jacobian(r, xs)], inline)
    return model, residual


def _total(terms: list):
    """The sum of SX terms (no 0 + first term: one stage's sum is that stage's expression itself)."""
    total = terms[0]
    for term in terms[1:]:
        total = total + term
    return total


class _CondensedQP:
    """The QP-data function ``(p, U, lbu, ubu) -> (h, g, a, lba, uba, lbx, ubx, course, stage, U0)`` and its sizes.

    ``U``: the blocks' start commands, ``U0`` the same clamped to ``[lbu, ubu]``, where the QP is
    linearized (the QP's variables are steps from it); ``course``: the rollout's course at the nodes.
    """

    def __init__(self, lags: InnerLoopLags, envelope: Envelope, o: NMPCOptions):
        N, nx, nu = o.horizon_steps, N_STATES, N_COMMANDS
        self.N = N
        terrain = o.terrain_clearance_m is not None
        self.n_s = N if terrain else 0
        bank_bound = envelope.max_bank_rad - o.bank_margin_rad
        if bank_bound <= 0:
            raise ValueError(f"NMPC option bank_margin ({math.degrees(o.bank_margin_rad):g} deg) leaves no bank below the "
                             f"airframe's limit ({math.degrees(envelope.max_bank_rad):g} deg)")
        x0, wind, u_prev, v_ref = ca.SX.sym("x0", nx), ca.SX.sym("wind", 3), ca.SX.sym("u_prev", nu), ca.SX.sym("v_ref")
        along, s0, length = ca.SX.sym("along"), ca.SX.sym("s0"), ca.SX.sym("length")
        rows, terrain_heights = ca.SX.sym("rows", STAGE_PARAMS, N), ca.SX.sym("terrain", N)
        # The parameters: flight.nmpc's first 14 (state, wind, last command, cruise), then the along-path
        # speed, the arc length of the aircraft's projection, the path's length (_HEAD in all), the
        # path table's rows interpolated at the horizon's arc lengths (Reference.rows_at) and the
        # terrain heights: the stage parameters of flight.nmpc are computed here, in the compiled
        # function, instead of by numpy at every step.
        p = ca.vertcat(x0, wind, u_prev, v_ref, along, s0, length, ca.vec(rows), terrain_heights)
        # how far each stage's arc length (RTIController._write_parameters' formula) lies past the path's end
        beyond = ca.vertcat(*[ca.fmax((k + 1) * (along * o.dt_s) + s0 - length, 0.0) for k in range(N)])
        stage = self._stage_parameters(rows, beyond, terrain_heights, along, v_ref, bank_bound)
        self.blocks = block_lengths(o)  # stages per command (move blocking)
        self.first_stage = np.cumsum((0,) + self.blocks[:-1])  # each block's first stage
        n_b = self.n_b = len(self.blocks)
        self.n_dU = nu * n_b
        V = ca.SX.sym("V", nu, n_b)  # the blocks' commands; stage k flies its block's
        U = ca.horzcat(*[V[:, b] for b, length in enumerate(self.blocks) for _ in range(length)])
        lbu, ubu = ca.SX.sym("lbu", nu), ca.SX.sym("ubu", nu)
        model, residual = _stage_functions(lags, o)

        X, A, B, Q, q = [x0], [], [], [], []
        for k in range(N):  # forward: the rollout from the measured state and the stage Jacobians
            x_next, A_k, B_k = model(X[k], U[:, k], wind)
            r_k, C_k = residual(x_next, stage[0:6, k], wind)
            X.append(x_next)
            A.append(A_k)
            B.append(B_k)
            Q.append(ca.mtimes(C_k.T, C_k))
            q.append(ca.mtimes(C_k.T, r_k))
        H_uu, g_u = self._condense(A, B, Q, q, self.blocks)
        r_u = self._command_residuals(U, stage, u_prev, v_ref, o)
        J_u = ca.DM(ca.evalf(ca.jacobian(r_u, ca.vec(V))))  # constant: the command residuals are linear
        H_uu = H_uu + 2.0 * ca.mtimes(J_u.T, J_u)
        g_u = g_u + 2.0 * ca.mtimes(J_u.T, r_u)
        dU_low = ca.repmat(lbu, n_b, 1) - ca.vec(V)
        dU_high = ca.repmat(ubu, n_b, 1) - ca.vec(V)
        if terrain:
            z_rows = self._height_rows(A, B, self.blocks)
            heights = ca.vertcat(*[X[k + 1][2] for k in range(N)])
            h = ca.diagcat(H_uu, 2.0 * o.w_terrain_slack_per_m ** 2 * ca.DM.eye(N))
            g = ca.vertcat(g_u, ca.DM.zeros(N))
            a = ca.horzcat(z_rows, ca.DM.eye(N))
            lba = stage[8, :].T + o.terrain_clearance_m - heights
            uba = ca.DM.ones(N) * _INFINITY
            lbx = ca.vertcat(dU_low, ca.DM.zeros(N))
            ubx = ca.vertcat(dU_high, ca.DM.ones(N) * _INFINITY)
        else:
            h, g, a = H_uu, g_u, ca.SX(0, self.n_dU)
            lba = uba = ca.SX(0, 1)
            lbx, ubx = dU_low, dU_high
        self.sparsity = {"h": h.sparsity(), "a": a.sparsity()}
        course = ca.vertcat(*[x[3] for x in X])
        at_point = ca.Function("at_point", [p, ca.vec(V), lbu, ubu], [h, g, a, lba, uba, lbx, ubx, course, stage])
        # The linearization point: the start commands clamped to this step's bounds (here, not in numpy).
        guess = ca.SX.sym("U", self.n_dU)
        point = ca.fmax(ca.fmin(guess, ca.repmat(ubu, n_b, 1)), ca.repmat(lbu, n_b, 1))
        self.function = ca.Function("nmpc_qp_data", [p, guess, lbu, ubu], [*at_point(p, point, lbu, ubu), point],
                                    ["p", "U", "lbu", "ubu"],
                                    ["h", "g", "a", "lba", "uba", "lbx", "ubx", "course", "stage", "U0"])
        self.n_w = self.n_dU + self.n_s
        self.lbu = np.array([-bank_bound, -envelope.max_descent_rad, envelope.min_speed_mps])
        self.ubu = np.array([bank_bound, envelope.max_climb_rad, envelope.max_speed_mps])

    @staticmethod
    def _stage_parameters(rows, beyond, terrain_heights, along, cruise, bank_bound):
        """:meth:`flight.nmpc.NMPCController._parameters`' stage block (9 x N) from the interpolated path rows."""
        stages = []
        for k in range(rows.shape[1]):
            raw = rows[3:6, k]
            tangent = raw / ca.sqrt(ca.sumsqr(raw))
            # Past the end of the path the reference continues straight along the last tangent.
            position = rows[0:3, k] + beyond[k] * tangent
            # Coordinated-turn bank for the path's horizontal curvature (positive bank turns right).
            phi_ff = -ca.atan(rows[7, k] * along * cruise / GRAVITY_MPS2)
            phi_ff = ca.fmin(ca.fmax(phi_ff, -bank_bound), bank_bound)
            gamma = ca.asin(ca.fmin(ca.fmax(tangent[2], -1.0), 1.0))
            stages.append(ca.vertcat(position, tangent, phi_ff, gamma, terrain_heights[k]))
        return ca.horzcat(*stages)

    @staticmethod
    def _condense(A, B, Q, q, blocks):
        """Gauss-Newton Hessian and gradient of the state residuals in the block commands (backward recursion).

        ``x_{k+1}`` depends on ``u_j`` (j <= k) through ``Phi(k, j) B_j``, ``Phi(k, j) = A_k ... A_{j+1}``;
        ``W_j``, ``w_j``: the Hessian and gradient of the residuals from ``x_{j+1}`` on in ``x_{j+1}``.
        A block's command moves every stage of the block, so its Hessian column is the sum of its
        stages' columns: ``M_i = sum_{j in b, j >= i} Phi(j, i)^T W_j B_j``, one backward sweep per
        block, and ``2 B_i^T M_i`` is the sum of the stage Hessian blocks ``(i, j in b, j >= i)``.
        """
        N = len(B)
        W, w = [None] * N, [None] * N
        W[N - 1], w[N - 1] = Q[N - 1], q[N - 1]
        for j in range(N - 2, -1, -1):
            W[j] = Q[j] + ca.mtimes(ca.mtimes(A[j + 1].T, W[j + 1]), A[j + 1])
            w[j] = q[j] + ca.mtimes(A[j + 1].T, w[j + 1])
        WB = [ca.mtimes(W[j], B[j]) for j in range(N)]
        n_b = len(blocks)
        H = [[None] * n_b for _ in range(n_b)]
        g = [None] * n_b
        starts = np.cumsum((0,) + tuple(blocks))
        block_of = [b for b, length in enumerate(blocks) for _ in range(length)]
        for b in range(n_b - 1, -1, -1):
            first, last = int(starts[b]), int(starts[b + 1]) - 1
            g[b] = _total([2.0 * ca.mtimes(B[i].T, w[i]) for i in range(first, last + 1)])
            sums = [None] * n_b  # row block a: sum over its stages of 2 B_i^T M_i
            M = None
            for i in range(last, -1, -1):
                if M is None:
                    M = WB[i]
                else:
                    M = ca.mtimes(A[i + 1].T, M)
                    if i >= first:
                        M = M + WB[i]
                term = 2.0 * ca.mtimes(B[i].T, M)
                a = block_of[i]
                sums[a] = term if sums[a] is None else sums[a] + term
            for a in range(b):
                H[a][b] = sums[a]
                H[b][a] = sums[a].T
            if first == last:
                H[b][b] = sums[b]  # one stage: 2 B^T W B, as without blocking
            else:  # the upper sum T (j >= i) counts each stage pair once: T + T^T less the diagonal
                diagonal = _total([2.0 * ca.mtimes(B[i].T, WB[i]) for i in range(first, last + 1)])
                full = sums[b] + sums[b].T - diagonal
                H[b][b] = 0.5 * (full + full.T)
        return ca.blockcat(H), ca.vertcat(*g)

    @staticmethod
    def _height_rows(A, B, blocks):
        """d z_{k+1} / d V for every stage (N x 3 n_b; the blocks' columns sum their stages')."""
        N, nu = len(B), N_COMMANDS
        block_of = [b for b, length in enumerate(blocks) for _ in range(length)]
        rows = []
        for k in range(N):
            v = ca.SX(ca.DM([[0, 0, 1, 0, 0, 0, 0]]))
            columns = [None] * len(blocks)
            for j in range(k, -1, -1):
                term = ca.mtimes(v, B[j])
                a = block_of[j]
                columns[a] = term if columns[a] is None else columns[a] + term
                if j:
                    v = ca.mtimes(v, A[j])
            rows.append(ca.horzcat(*[c if c is not None else ca.SX(1, nu) for c in columns]))
        return ca.vertcat(*rows)

    @staticmethod
    def _command_residuals(U, stage, u_prev, v_ref, o: NMPCOptions):
        res = []
        for k in range(U.shape[1]):
            res += [o.w_bank_feedforward_per_rad * (U[0, k] - stage[6, k]),
                    o.w_flight_path_per_rad * (U[1, k] - stage[7, k]),
                    o.w_airspeed_per_mps * (U[2, k] - v_ref)]
            du = (U[:, k] - (u_prev if k == 0 else U[:, k - 1])) / o.dt_s
            res += [o.w_bank_rate_s_per_rad * du[0], o.w_flight_path_rate_s_per_rad * du[1],
                    o.w_airspeed_rate_s_per_mps * du[2]]
        return ca.vertcat(*res)


class _Buffered:
    """A CasADi function called through its buffer on persistent numpy arrays (shared with other calls)."""

    def __init__(self, function, inputs: dict, outputs: dict | None = None):
        self.function = function
        self.inputs = {name: inputs.get(name, np.zeros(function.nnz_in(i))) for i, name in enumerate(function.name_in())}
        outputs = outputs or {}
        self.outputs = {name: outputs.get(name, np.zeros(function.nnz_out(i)))
                        for i, name in enumerate(function.name_out())}
        self._buffer, self.evaluate = function.buffer()
        for i, name in enumerate(function.name_in()):
            self._buffer.set_arg(i, memoryview(self.inputs[name]))
        for i, name in enumerate(function.name_out()):
            self._buffer.set_res(i, memoryview(self.outputs[name]))

    def stats(self) -> dict:
        return self._buffer.stats()


# The QP-data functions built in this process, by everything they depend on: building one (the SX graph,
# then its C source to find the compiled library) costs about 0.3 s of CPU, as much as a whole flight
# of a minute, and a batch worker or a benchmark flies many flights with the same airframe and options.
_BUILT: dict = {}
_BUILT_MAX = 8  # a sweep over many options keeps only the latest few (each holds an SX graph)


def _built_qp(lags: InnerLoopLags, envelope: Envelope, o: NMPCOptions) -> tuple[_CondensedQP, ca.Function, bool]:
    """``(problem, QP-data function, compiled)`` for these lags, envelope and options (built once per process)."""
    key = (lags, envelope, o, o.compile and c_compiler(), o.compile and str(cache_dir()))
    built = _BUILT.get(key)
    if built is None:
        qp = _CondensedQP(lags, envelope, o)
        data, compiled = compiled_function(qp.function) if o.compile else (qp.function, False)
        if len(_BUILT) >= _BUILT_MAX:
            del _BUILT[next(iter(_BUILT))]  # the oldest
        built = _BUILT[key] = (qp, data, compiled)
    return built


class RTIController(NMPCController):
    """The NMPC of :mod:`flight.nmpc` in real-time iteration on a condensed QP (see the module docstring)."""

    name = "nmpc"

    @staticmethod
    def _horizontal_norm(x: float, y: float) -> float:
        # Not math.hypot: its rounding differs from C's hypot (and between Python versions), and the
        # compiled step (flight.rti_step) computes this same square root.
        return math.sqrt(x * x + y * y)

    def _build(self) -> None:
        o = self.options
        qp, data, self.compiled = _built_qp(self.lags, self.envelope, o)
        self.problem = qp
        self._data = _Buffered(data, {})
        shared = {name: self._data.outputs[name] for name in ("h", "g", "a", "lba", "uba", "lbx", "ubx")}
        self._qp = _Buffered(ca.conic("nmpc_qp", o.qp_solver, qp.sparsity, self._qp_options(o)), shared)
        self._failing_qp = None  # the QP solver with no iterations allowed (injected failures): built on use
        self._step_library = rti_step.library()  # the step around the QP in C, or None (Python)
        self._bank_bound_rad = float(qp.ubu[0])
        self._n_dU = qp.n_dU
        N, n_b, inputs, outputs = qp.N, qp.n_b, self._data.inputs, self._data.outputs
        # This step's command bounds are written straight into the QP data's inputs (the bank's never change).
        self._lbu, self._ubu = inputs["lbu"], inputs["ubu"]
        self._lbu[:], self._ubu[:] = qp.lbu, qp.ubu
        self._block_of = np.repeat(np.arange(n_b), qp.blocks)  # stage k flies block _block_of[k]
        self._solution = np.empty(qp.n_dU)  # the last solution's commands, block by block (self._U once solved)
        self._guess_blocks = inputs["U"].reshape((n_b, N_COMMANDS))  # per-step views, allocated once
        self._solution_blocks = self._solution.reshape((n_b, N_COMMANDS))
        self._step_dU = self._qp.outputs["x"][:qp.n_dU]  # the QP step's commands (a view)
        self._stage_s = np.empty(N)
        p = inputs["p"]
        self._rows_view = p[_HEAD:_HEAD + N * STAGE_PARAMS].reshape((N, STAGE_PARAMS))
        self._terrain_view = p[_HEAD + N * STAGE_PARAMS:]
        self._stage_out = outputs["stage"].reshape((N, STAGE_PARAMS))  # row k: stage k's parameters
        # A shift by one stage: each block starts from the command the old plan flew one stage after its start.
        self._shift_one = self._block_of[np.minimum(1 + qp.first_stage, N - 1)]

    @staticmethod
    def _qp_options(o: NMPCOptions, *, failing: bool = False) -> dict:
        # error_on_fail: a failed QP raises, so a solved one needs no look at the solver's stats
        # (reading them builds a dict of 15 entries: about a tenth of the solve).
        options = {"error_on_fail": True, **_QP_OPTIONS[o.qp_solver]}
        if failing:  # daqp with no iteration allowed cannot solve a QP: the real failure path
            options = {"error_on_fail": True, "daqp": {"iter_limit": 0}}
        return options

    @property
    def failing_qp(self) -> _Buffered:
        if self._failing_qp is None:
            failing = ca.conic("nmpc_qp_fail", "daqp", self.problem.sparsity, self._qp_options(self.options, failing=True))
            self._failing_qp = _Buffered(failing, self._qp.inputs)
        return self._failing_qp

    def reset(self, reference, state0: AircraftState) -> None:
        super().reset(reference, state0)
        self._U: np.ndarray | None = None  # the last solution's commands, (3 n_b) block by block
        self._u_prev = self._u_prev.tolist()
        self._compiled_step = self._compiled_step_for(reference)

    def _compiled_step_for(self, reference) -> rti_step.Bound | None:
        """This flight's arrays bound to :mod:`flight.rti_step`, or None (no compiler, or an envelope
        table that is not an :class:`EnvelopeTable`): the step runs in Python then."""
        table, tables = self.envelope_table, reference.compiled_tables()
        if self._step_library is None or tables is None or not (table is None or isinstance(table, EnvelopeTable)):
            return None
        e, qp, inputs, outputs = self.envelope, self.problem, self._data.inputs, self._data.outputs
        if table is None:  # one level: the envelope itself at every altitude
            levels, rows, slopes = [0.0], [(e.min_speed_mps, e.max_speed_mps, e.max_climb_rad, e.max_descent_rad)], []
        else:
            levels, rows, slopes = table.bound_levels()
        arrays = {**dict(zip(("x", "y", "z", "table", "segments"), tables)), "tangents": reference.tangent,
                  "params": inputs["p"], "guess": inputs["U"], "lbu": self._lbu, "ubu": self._ubu,
                  "solution": self._solution, "start": outputs["U0"], "step": self._qp.outputs["x"],
                  "course": outputs["course"], "plan_course": np.zeros(qp.N + 1), "levels": np.array(levels, dtype=float),
                  "level_rows": np.array(rows, dtype=float).ravel(), "level_slopes": np.array(slopes, dtype=float).ravel(),
                  "block_of": self._block_of.astype(float), "first_stage": qp.first_stage.astype(float),
                  "stage_s": self._stage_s}
        sizes = {"table": len(reference.s_m), "stages": qp.N, "blocks": qp.n_b, "levels": len(levels), "head": _HEAD}
        bank, gamma, speed = self._u_prev
        scalars = {"spacing": reference.spacing_m, "length": reference.length_m, "dt": self.options.dt_s,
                   "wind_x": self._wind[0], "wind_y": self._wind[1], "wind_z": self._wind[2],
                   "wind_speed": self._wind_speed_mps, "bank_bound": self._bank_bound_rad,
                   "design_cruise": e.cruise_speed_mps, "climbing_plan": CLIMBING_PLAN_RAD,
                   "slow_margin": SLOW_MARGIN_MPS, "climb_speed_margin": CLIMB_SPEED_MARGIN_MPS, "s": self._s_m,
                   "u_prev_bank": bank, "u_prev_gamma": gamma, "u_prev_speed": speed}
        return rti_step.bind(self._step_library, arrays, sizes, scalars)

    def step(self, state: AircraftState) -> tuple[Command, ControllerStats]:
        compiled = self._compiled_step
        if compiled is None:
            bounds = self._prepare(state)
        else:  # the same arithmetic in C (flight.rti_step)
            lib, pointers, sizes, scalars_at, scalars, _ = compiled
            (px, py, pz), (vx, vy, vz) = state.position_m.tolist(), state.velocity_mps.tolist()
            lib.fw_rti_prepare(pointers, sizes, scalars_at, px, py, pz, vx, vy, vz, state.airspeed_mps,
                               state.roll_rad, state.t_s)
            self._write_terrain_heights()
            if self._U is None:
                self._write_start(state.t_s)  # the first step's feed-forward start (Python's)
        o = self.options
        qp = self.failing_qp if self._steps in o.inject_failure_steps else self._qp
        self._steps += 1
        tic, tic_cpu = time.perf_counter(), time.thread_time()
        status, iterations, detail = self._iterate(qp)
        solve_time_s, solve_cpu_s = time.perf_counter() - tic, time.thread_time() - tic_cpu
        if status != STATUS_FAILED and solve_time_s > o.max_solve_time_s:
            status, detail = STATUS_FAILED, f"solve took {solve_time_s:.3g} s > max_solve_time_s {o.max_solve_time_s:g} s"
        if status != STATUS_FAILED:
            if qp is not self._qp:  # the step is read from the QP's own solution
                self._step_dU[:] = qp.outputs["x"][: self._n_dU]
            if compiled is None:
                bank, gamma, speed = self._finish(state, bounds)
            else:
                lib.fw_rti_finish(pointers, sizes, scalars_at, state.t_s)
                bank, gamma, speed = scalars[rti_step.COMMAND].tolist()
                self._plan_t_s = state.t_s
            self._U = self._w = self._solution  # a solution exists: the next start is a shift of it
            fallback = FALLBACK_NONE
        else:
            if compiled is not None:
                self._s_m = scalars[rti_step.SCALAR["s"]].item()  # where the fallback's guidance law starts
            u, fallback = self._fallback(state)
            bank, gamma, speed = u.tolist()
            if compiled is not None:
                scalars[rti_step.U_PREV] = bank, gamma, speed
        self._u_prev = [bank, gamma, speed]
        return Command(bank, gamma, speed), ControllerStats(status, iterations, solve_time_s, fallback, detail,
                                                                   solve_cpu_s)

    def _prepare(self, state: AircraftState) -> tuple[float, float, float, float]:
        """The QP's inputs for this step (projection, command bounds, parameters, start) in Python;
        returns this step's flight-path and airspeed bounds."""
        reference = self._reference
        vx, vy, vz = state.velocity_mps.tolist()
        window = 4.0 * max(math.sqrt(vx * vx + vy * vy + vz * vz), 1.0) + 50.0
        self._s_m = reference.project_s(state.position_m, self._s_m, window)
        tangent_now = reference.tangent_at(self._s_m)
        flight_path_rad = math.asin(min(max(tangent_now[2], -1.0), 1.0))  # as Reference.at computes it
        gamma_low, gamma_high, speed_low, speed_high, cruise = command_bound_values(
            self.envelope, state.position_m[2].item(), state.airspeed_mps, flight_path_rad, self.envelope_table)
        lbu, ubu = self._lbu, self._ubu  # the QP data's inputs: over the whole horizon, clamped there
        lbu[1], ubu[1], lbu[2], ubu[2] = gamma_low, gamma_high, speed_low, speed_high
        self._write_parameters(state, (vx, vy, vz), tangent_now, cruise)
        self._write_start(state.t_s)
        return gamma_low, gamma_high, speed_low, speed_high

    def _finish(self, state: AircraftState, bounds: tuple) -> list:
        """The new plan from the solved QP, and its first command within this step's bounds."""
        gamma_low, gamma_high, speed_low, speed_high = bounds
        outputs = self._data.outputs
        U = np.add(outputs["U0"], self._step_dU, out=self._solution)
        self._plan_course = outputs["course"].tolist()
        self._plan_t_s = state.t_s
        bank, gamma, speed = U[0:3].tolist()
        return [min(max(bank, -self._bank_bound_rad), self._bank_bound_rad), min(max(gamma, gamma_low), gamma_high),
                min(max(speed, speed_low), speed_high)]

    def _write_parameters(self, state: AircraftState, velocity: tuple, tangent_now: tuple, cruise: float) -> None:
        """The QP data's parameters (layout of :class:`_CondensedQP`) written in place.

        Python only samples the path: the horizon's arc lengths advanced at the along-path ground
        speed (as :meth:`NMPCController._parameters`) and the table rows there, one gather; the stage
        parameters are computed from them inside the compiled function.
        """
        o, reference, p = self.options, self._reference, self._data.inputs["p"]
        vx, vy, vz = velocity
        along = vx * tangent_now[0] + vy * tangent_now[1] + vz * tangent_now[2]
        along = min(max(along, 0.5 * cruise), 1.5 * cruise + self._wind_speed_mps)
        length = reference.length_m
        p[0:_HEAD] = [*self._measured_values(state), *self._wind, *self._u_prev, cruise, along, self._s_m, length]
        s = np.multiply(self._stage_index, along * o.dt_s, out=self._stage_s)
        s += self._s_m
        if s[-1] > length:  # past the path's end (the compiled function continues the path straight)
            np.minimum(s, length, out=s)  # s >= 0: it starts at the projection, along > 0
        reference.rows_at(s, out=self._rows_view)
        self._write_terrain_heights()

    def _write_terrain_heights(self) -> None:
        if self.terrain is not None and self.options.terrain_clearance_m is not None:
            self._data.evaluate()  # the horizon's reference points, then the terrain under them
            stage = self._stage_out
            self._terrain_view[:] = np.asarray(self.terrain.height(stage[:, 0], stage[:, 1]), dtype=float).reshape(-1)

    def _write_start(self, t_s: float) -> None:
        """The QP data's start commands: the last solution shifted by the elapsed time (its last command
        held), feed-forward on the first step; the QP data clamp them to this step's bounds.

        With move blocking each block takes the shifted plan's command at the block's first stage.
        """
        qp, guess = self.problem, self._data.inputs["U"]
        if self._U is None:
            self._data.evaluate()  # the stage parameters for these parameters (the commands do not matter)
            stage = self._stage_out[qp.first_stage]
            blocks = self._guess_blocks
            blocks[:, 0], blocks[:, 1], blocks[:, 2] = stage[:, 6], stage[:, 7], self._data.inputs["p"][N_STATES + 6]
            return
        shift = math.floor(max((t_s - self._plan_t_s) / self.options.dt_s, 0.0) + 1e-9)
        if shift == 0:  # a control period shorter than dt_s: the last solution as it is
            guess[:] = self._U
        elif shift == 1:  # a control period of dt_s: its index precomputed
            np.take(self._solution_blocks, self._shift_one, axis=0, out=self._guess_blocks)
        else:
            index = self._block_of[np.minimum(shift + qp.first_stage, qp.N - 1)]
            np.take(self._solution_blocks, index, axis=0, out=self._guess_blocks)

    def _fallback(self, state: AircraftState) -> tuple[np.ndarray, int]:
        if self._U is not None:  # the last plan stage by stage (only a fallback needs it)
            self._plan_U = self._solution_blocks[self._block_of].T
        return super()._fallback(state)

    def _iterate(self, qp: _Buffered) -> tuple[int, int, str]:
        """One Gauss-Newton step (a second one when the first moves a command by more than the threshold)."""
        o = self.options
        for iteration in (1, 2):
            self._data.evaluate()
            try:
                qp.evaluate()  # from x0 = 0 (never written): no step from the shifted solution is its best guess
            except RuntimeError:  # the QP solver did not succeed (error_on_fail)
                return STATUS_FAILED, iteration, str(qp.stats().get("return_status", "qp failed"))
            step = qp.outputs["x"]
            if not math.isfinite(step @ step):  # a NaN or an inf anywhere makes this one (no wrapper, unlike sum)
                return STATUS_FAILED, iteration, "non-finite QP step"
            dU = step[: self._n_dU]
            if (iteration == 2 or o.second_iteration_bank_rad == math.inf
                    or float(np.max(np.abs(dU[0::3]))) <= o.second_iteration_bank_rad):
                return STATUS_ITERATION_LIMIT, iteration, ""
            # re-linearize at the first step's solution (the QP data clamp it to the bounds)
            np.add(self._data.outputs["U0"], dU, out=self._data.inputs["U"])
        raise AssertionError("unreachable")
