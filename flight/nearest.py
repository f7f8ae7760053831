"""The path projection's nearest-point search and the horizon's table rows in C: the same numbers as
:class:`flight.reference.Reference`'s numpy and Python code, without a numpy call per step.

Every control step projects the aircraft on the path (a scan of a few hundred table points, then a
refinement on the two segments beside the nearest one), and every log row does after the flight.
In numpy the scan is a handful of calls on short arrays, whose fixed costs, between JSBSim steps
that evict their code and data from the caches, made the projection a fifth of the NMPC's step.
Here the same arithmetic, operation by operation (squared distances summed x, y, then z; the first
nearest point; ``t`` clamped as ``min(max(t, 0), 1)``; no contraction into fused multiply-adds),
runs in C, built once per machine with the system compiler (:func:`flight.codegen.compiled_library`)
and called through :mod:`ctypes`. Without a compiler :func:`library` is None and the reference
keeps its numpy and Python code, with the same results (tested).
"""

from __future__ import annotations

import ctypes
import functools

from flight.codegen import c_library

SOURCE = b"""
static double fw_refine(const double *table, long n, double px, double py, double pz, long j, double ds) {
    double best_s = (double)j * ds, best_d = 1.0 / 0.0;
    for (long a = j - 1; a <= j; ++a) {
        if (a < 0 || a + 1 >= n) continue;
        const double *p = table + 3 * a, *q = table + 3 * (a + 1);
        double sx = q[0] - p[0], sy = q[1] - p[1], sz = q[2] - p[2];
        double rx = px - p[0], ry = py - p[1], rz = pz - p[2];
        double t = (sx * rx + sy * ry + sz * rz) / (sx * sx + sy * sy + sz * sz);
        t = (0.0 > t) ? 0.0 : t;  /* Python's max(t, 0.0) */
        t = (1.0 < t) ? 1.0 : t;  /* Python's min(t, 1.0) */
        double fx = rx - t * sx, fy = ry - t * sy, fz = rz - t * sz;
        double d = fx * fx + fy * fy + fz * fz;
        if (d < best_d) { best_s = ((double)a + t) * ds; best_d = d; }
    }
    return best_s;
}

double fw_project(const double *x, const double *y, const double *z, const double *table, long n, double ds,
                  double px, double py, double pz, double s_prev, double window, int windowed) {
    long lo = (long)(s_prev / ds);
    lo = lo < 0 ? 0 : (lo > n - 1 ? n - 1 : lo);
    long hi = n;
    if (windowed) {
        hi = lo + (long)(window / ds) + 3;
        hi = hi > n ? n : hi;
    }
    long j = lo;
    double best = 0.0;
    for (long k = lo; k < hi; ++k) {
        double dx = x[k] - px, dy = y[k] - py, dz = z[k] - pz;
        double d = (dx * dx + dy * dy) + dz * dz;
        if (d != d) { j = k; break; }  /* numpy's argmin: the first NaN, else the first minimum */
        if (k == lo || d < best) { best = d; j = k; }
    }
    double s = fw_refine(table, n, px, py, pz, j, ds);
    if (windowed && s_prev > s) s = s_prev;  /* Python's max(s, s_prev) */
    return s;
}

void fw_rows_at(const double *segments, long n, double ds, const double *s, long count, double *out) {
    /* Reference.rows_at: segments has 18 columns per table segment (its lower row, then the difference
       to the next); out gets 9 columns per arc length (each s in [0, length]). */
    for (long k = 0; k < count; ++k) {
        double u = s[k] / ds;
        long i = (long)u;
        i = i > n - 2 ? n - 2 : i;
        double f = u - (double)i;
        const double *row = segments + 18 * i;
        for (int c = 0; c < 9; ++c) out[9 * k + c] = row[c] + row[9 + c] * f;
    }
}

void fw_project_sequence(const double *x, const double *y, const double *z, const double *table, long n, double ds,
                         const double *positions, long rows, double s_prev, double window, double *out) {
    double s = s_prev;
    for (long i = 0; i < rows; ++i) {
        s = fw_project(x, y, z, table, n, ds, positions[3 * i], positions[3 * i + 1], positions[3 * i + 2], s, window, 1);
        out[i] = s;
    }
}
"""


LIBRARY = "fw_nearest"  # the compiled library's name (in the compile cache and its events)
_POINTER, _SIZE, _REAL = ctypes.c_void_p, ctypes.c_long, ctypes.c_double
SIGNATURES = {
    "fw_project": ([_POINTER] * 4 + [_SIZE] + [_REAL] * 6 + [ctypes.c_int], _REAL),
    "fw_project_sequence": ([_POINTER] * 4 + [_SIZE, _REAL, _POINTER, _SIZE, _REAL, _REAL, _POINTER], None),
    "fw_rows_at": ([_POINTER, _SIZE, _REAL, _POINTER, _SIZE, _POINTER], None),
}


@functools.lru_cache(maxsize=1)
def library() -> ctypes.CDLL | None:
    """The compiled search (built on first use), or None without a working C compiler."""
    return c_library(LIBRARY, SOURCE, SIGNATURES)
