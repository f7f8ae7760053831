"""The real-time-iteration NMPC's arithmetic around its QP in C: the same numbers as its Python code.

A control step of :class:`flight.nmpc_rti.RTIController` is, besides the QP (compiled CasADi
code and daqp), a few dozen lines of Python: the projection on the path, the tangent there,
the command bounds at the altitude (:func:`flight.energy.command_bound_values`), the measured
state, the horizon's arc lengths and table rows, the shifted start commands, and after the solve
the new plan and the clamped first command. Between JSBSim steps, which evict the interpreter's
code and data from the caches, that Python cost twice the QP (about 95 of 160 us in flight,
measured 2026-12-17, docs/performance.md). Here the same arithmetic, operation by operation
(products rounded before sums, as Python rounds them: ``-ffp-contract=off``; Python's
``min(max(x, lo), hi)`` with its NaN rules; ``round`` half to even), in two C calls per step:
``fw_rti_prepare`` before the QP and ``fw_rti_finish`` after a solved one. Python keeps what is rare
(the first step's feed-forward start, terrain clearance's look-ups, fallbacks).

The controller's state lives in three arrays shared with C: ``pointers`` (the addresses of the
reference table, the QP's inputs and outputs and the controller's buffers, :data:`POINTERS`),
``sizes`` (:data:`SIZES`) and ``scalars`` (:data:`SCALARS`, read and written by both).
Built once per machine with the system compiler (:func:`flight.codegen.c_library`); without
one :func:`library` is None and the controller runs its Python code.
"""

from __future__ import annotations

import ctypes
import functools
from typing import NamedTuple

import numpy as np

from flight import nearest
from flight.codegen import c_library

POINTERS = ("x", "y", "z", "table", "tangents", "segments", "params", "guess", "lbu", "ubu", "solution", "start",
            "step", "course", "plan_course", "levels", "level_rows", "level_slopes", "block_of", "first_stage",
            "stage_s")
SIZES = ("table", "stages", "blocks", "levels", "head")
SCALARS = ("spacing", "length", "dt", "wind_x", "wind_y", "wind_z", "wind_speed", "bank_bound", "design_cruise",
           "climbing_plan", "slow_margin", "climb_speed_margin", "s", "plan_t", "has_plan", "u_prev_bank", "u_prev_gamma",
           "u_prev_speed", "gamma_low", "gamma_high", "speed_low", "speed_high", "cruise", "bank", "gamma", "speed")


SCALAR = {name: i for i, name in enumerate(SCALARS)}  # a scalar's index in the array
U_PREV = slice(SCALAR["u_prev_bank"], SCALAR["u_prev_speed"] + 1)  # the last command (bank, gamma, speed)
COMMAND = slice(SCALAR["bank"], SCALAR["speed"] + 1)  # this step's command, written by fw_rti_finish
LONG = np.dtype(f"i{ctypes.sizeof(ctypes.c_long)}")  # the sizes' C type


def _enum(prefix: str, names: tuple[str, ...]) -> bytes:
    return ("enum { " + ", ".join(f"{prefix}_{name.upper()}" for name in names) + " };\n").encode()


SOURCE = nearest.SOURCE + _enum("P", POINTERS) + _enum("N", SIZES) + _enum("S", SCALARS) + b"""
#include <math.h>
/* Python's max(a, b) and min(a, b): the first argument unless the second compares larger (smaller). */
#define PY_MAX(a, b) ((b) > (a) ? (b) : (a))
#define PY_MIN(a, b) ((b) < (a) ? (b) : (a))

static void fw_interp_levels(const double *levels, const double *rows, const double *slopes, long n, double x,
                             double *out) {
    /* aircraft.types._interp_levels for 4 columns */
    if (!(x > levels[0])) {
        for (int c = 0; c < 4; ++c) out[c] = (x == x) ? rows[c] : x;
        return;
    }
    if (x >= levels[n - 1]) {
        for (int c = 0; c < 4; ++c) out[c] = rows[4 * (n - 1) + c];
        return;
    }
    long j = 0;
    while (j + 1 < n && levels[j + 1] <= x) ++j;  /* bisect_right(levels, x) - 1 */
    double d = x - levels[j];
    for (int c = 0; c < 4; ++c) out[c] = slopes[4 * j + c] * d + rows[4 * j + c];
}

static void fw_tangent_at(double *const *ptr, const long *n, const double *sc, double s, double *t) {
    /* Reference.tangent_at */
    const double *tangents = ptr[P_TANGENTS];
    double c = PY_MIN(PY_MAX(s, 0.0), sc[S_LENGTH]);
    double u = c / sc[S_SPACING];
    long i = PY_MIN((long)u, n[N_TABLE] - 2);
    double f = u - (double)i;
    const double *a = tangents + 3 * i, *b = a + 3;
    double tx = a[0] + (b[0] - a[0]) * f, ty = a[1] + (b[1] - a[1]) * f, tz = a[2] + (b[2] - a[2]) * f;
    double norm = sqrt(tx * tx + ty * ty + tz * tz);
    t[0] = tx / norm; t[1] = ty / norm; t[2] = tz / norm;
}

static void fw_bounds(double *const *ptr, const long *n, double *sc, double altitude, double airspeed,
                      double flight_path) {
    /* flight.energy.command_bound_values on an EnvelopeTable's levels, into the QP's command bounds */
    double b[4];  /* min speed, max speed, max climb, max descent */
    fw_interp_levels(ptr[P_LEVELS], ptr[P_LEVEL_ROWS], ptr[P_LEVEL_SLOPES], n[N_LEVELS], altitude, b);
    double lowest = -b[3], highest = b[2];
    int climbing = flight_path > sc[S_CLIMBING_PLAN];
    if (climbing) lowest = PY_MAX(lowest, 0.0);
    if (airspeed < b[0] - sc[S_SLOW_MARGIN]) highest = PY_MIN(highest, 0.0);
    lowest = PY_MIN(lowest, highest);
    double v_max = PY_MAX(b[1], b[0]);
    double flight_speed = PY_MIN(PY_MAX(sc[S_DESIGN_CRUISE], b[0]), v_max);
    if (climbing) v_max = PY_MIN(v_max, flight_speed + sc[S_CLIMB_SPEED_MARGIN]);
    sc[S_GAMMA_LOW] = lowest;
    sc[S_GAMMA_HIGH] = highest;
    sc[S_SPEED_LOW] = b[0];
    sc[S_SPEED_HIGH] = v_max;
    sc[S_CRUISE] = flight_speed;
    double *lbu = ptr[P_LBU], *ubu = ptr[P_UBU];
    lbu[1] = lowest; ubu[1] = highest; lbu[2] = b[0]; ubu[2] = v_max;
}

static void fw_measured(double *const *ptr, const long *n, const double *sc, double px, double py, double pz,
                        double vx, double vy, double vz, double airspeed, double roll, double t, double *p) {
    /* NMPCController._measured_values */
    double ax = vx - sc[S_WIND_X], ay = vy - sc[S_WIND_Y], az = vz - sc[S_WIND_Z];
    double chi = atan2(ay, ax);
    double gamma = atan2(az, sqrt(ax * ax + ay * ay));
    if (sc[S_HAS_PLAN] != 0.0) {
        const double *course = ptr[P_PLAN_COURSE];
        double tau = (t - sc[S_PLAN_T]) / sc[S_DT];
        long i = PY_MIN((long)tau, n[N_STAGES] - 1);
        double chi_pred = course[i] + PY_MIN(tau - (double)i, 1.0) * (course[i + 1] - course[i]);
        double two_pi = 2.0 * 3.141592653589793;
        chi += two_pi * nearbyint((chi_pred - chi) / two_pi);
    }
    p[0] = px; p[1] = py; p[2] = pz; p[3] = chi; p[4] = gamma; p[5] = PY_MAX(airspeed, 1.0); p[6] = roll;
}

static void fw_start(double *const *ptr, const long *n, const double *sc, double t) {
    /* RTIController._write_start after a solution: each block from the shifted plan's command */
    double shift = floor(PY_MAX((t - sc[S_PLAN_T]) / sc[S_DT], 0.0) + 1e-9);
    const double *solution = ptr[P_SOLUTION], *first = ptr[P_FIRST_STAGE], *block_of = ptr[P_BLOCK_OF];
    double *guess = ptr[P_GUESS];
    long last = n[N_STAGES] - 1;
    for (long b = 0; b < n[N_BLOCKS]; ++b) {
        double a = shift + first[b];
        long stage = a < (double)last ? (long)a : last;
        long from = (long)block_of[stage];
        for (int c = 0; c < 3; ++c) guess[3 * b + c] = solution[3 * from + c];
    }
}

void fw_rti_prepare(double *const *ptr, const long *n, double *sc, double px, double py, double pz, double vx,
                    double vy, double vz, double airspeed, double roll, double t) {
    double speed = sqrt(vx * vx + vy * vy + vz * vz);
    double window = 4.0 * PY_MAX(speed, 1.0) + 50.0;
    double s = fw_project(ptr[P_X], ptr[P_Y], ptr[P_Z], ptr[P_TABLE], n[N_TABLE], sc[S_SPACING], px, py, pz,
                          sc[S_S], window, 1);
    sc[S_S] = s;
    double tangent[3];
    fw_tangent_at(ptr, n, sc, s, tangent);
    double flight_path = asin(PY_MIN(PY_MAX(tangent[2], -1.0), 1.0));
    fw_bounds(ptr, n, sc, pz, airspeed, flight_path);
    double cruise = sc[S_CRUISE], length = sc[S_LENGTH];
    double along = vx * tangent[0] + vy * tangent[1] + vz * tangent[2];
    along = PY_MIN(PY_MAX(along, 0.5 * cruise), 1.5 * cruise + sc[S_WIND_SPEED]);
    double *p = ptr[P_PARAMS];
    fw_measured(ptr, n, sc, px, py, pz, vx, vy, vz, airspeed, roll, t, p);
    p[7] = sc[S_WIND_X]; p[8] = sc[S_WIND_Y]; p[9] = sc[S_WIND_Z];
    p[10] = sc[S_U_PREV_BANK]; p[11] = sc[S_U_PREV_GAMMA]; p[12] = sc[S_U_PREV_SPEED];
    p[13] = cruise; p[14] = along; p[15] = s; p[16] = length;
    long N = n[N_STAGES];
    double *stage_s = ptr[P_STAGE_S], step = along * sc[S_DT];
    for (long k = 0; k < N; ++k) stage_s[k] = (double)(k + 1) * step + s;
    if (stage_s[N - 1] > length)  /* past the path's end: np.minimum(s, length), NaN kept */
        for (long k = 0; k < N; ++k) stage_s[k] = stage_s[k] > length ? length : stage_s[k];
    fw_rows_at(ptr[P_SEGMENTS], n[N_TABLE], sc[S_SPACING], stage_s, N, p + n[N_HEAD]);
    if (sc[S_HAS_PLAN] != 0.0) fw_start(ptr, n, sc, t);
}

void fw_rti_finish(double *const *ptr, const long *n, double *sc, double t) {
    /* RTIController.step after a solved QP: the new plan, and its first command within this step's bounds */
    const double *start = ptr[P_START], *step = ptr[P_STEP], *course = ptr[P_COURSE];
    double *solution = ptr[P_SOLUTION], *plan_course = ptr[P_PLAN_COURSE];
    for (long k = 0; k < 3 * n[N_BLOCKS]; ++k) solution[k] = start[k] + step[k];
    for (long k = 0; k <= n[N_STAGES]; ++k) plan_course[k] = course[k];
    sc[S_PLAN_T] = t;
    sc[S_HAS_PLAN] = 1.0;  /* a solution, its course and its time */
    double bound = sc[S_BANK_BOUND];
    double bank = PY_MIN(PY_MAX(solution[0], -bound), bound);
    double gamma = PY_MIN(PY_MAX(solution[1], sc[S_GAMMA_LOW]), sc[S_GAMMA_HIGH]);
    double speed = PY_MIN(PY_MAX(solution[2], sc[S_SPEED_LOW]), sc[S_SPEED_HIGH]);
    sc[S_BANK] = sc[S_U_PREV_BANK] = bank;
    sc[S_GAMMA] = sc[S_U_PREV_GAMMA] = gamma;
    sc[S_SPEED] = sc[S_U_PREV_SPEED] = speed;
}
"""


class Bound(NamedTuple):
    """One flight's arrays bound to the compiled step: call ``prepare``/``finish`` with these addresses."""

    lib: ctypes.CDLL
    pointers_at: int  # the address of ``pointers`` (POINTERS' order)
    sizes_at: int
    scalars_at: int
    scalars: np.ndarray  # SCALARS' order, read and written by both C and Python
    keep: tuple  # the arrays whose addresses C holds, alive as long as this


def bind(lib: ctypes.CDLL, arrays: dict, sizes: dict, scalars: dict) -> Bound:
    """``arrays``: every name of :data:`POINTERS` to a C-contiguous float64 array (or an address
    already kept alive elsewhere); ``sizes``: every name of :data:`SIZES`; ``scalars``: the inputs
    among :data:`SCALARS` (the rest start at 0)."""
    addresses = []
    for name in POINTERS:
        array = arrays[name]
        if not isinstance(array, int) and not (array.dtype == np.float64 and array.flags.c_contiguous):
            raise TypeError(f"rti_step.bind: {name} must be a C-contiguous float64 array, got {array.dtype}")
        addresses.append(array if isinstance(array, int) else array.ctypes.data)
    pointers = np.array(addresses, dtype=np.uintp)
    size_array = np.array([sizes[name] for name in SIZES], dtype=LONG)
    values = np.zeros(len(SCALARS))
    for name, value in scalars.items():
        values[SCALAR[name]] = value
    return Bound(lib, pointers.ctypes.data, size_array.ctypes.data, values.ctypes.data, values,
                 (pointers, size_array, tuple(arrays.values())))


SIGNATURES = {
    "fw_rti_prepare": ([ctypes.c_void_p] * 3 + [ctypes.c_double] * 9, None),
    "fw_rti_finish": ([ctypes.c_void_p] * 3 + [ctypes.c_double], None),
}


@functools.lru_cache(maxsize=1)
def library() -> ctypes.CDLL | None:
    """The compiled step (built on first use), or None without a working C compiler."""
    return c_library("fw_rti_step", SOURCE, SIGNATURES)
