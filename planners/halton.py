"""Randomly permuted Halton points and the terrain-aware initialization of the IPSO paper (§2.1).

Permuted Halton, exactly as §2.1 writes it. Coordinate ``d`` uses the ``d``-th prime ``b_d`` as
base and one random permutation ``sigma_d`` of the digits ``{0, ..., b_d - 1}`` (drawn from
``rng``, one per base/dimension). Point ``n >= 1`` has, in coordinate ``d``::

    p_d(n) = sum_{k=0}^{K} sigma_d(a_k) / b_d^(k+1),   K = floor(log_{b_d} n),
    a_k = floor(n / b_d^k) mod b_d                      (the k-th base-b_d digit of n)

so exactly the ``K + 1`` significant digits of ``n`` are permuted. Note that when
``sigma_d(0) != 0`` the digits beyond ``K`` (zeros of ``n``) would contribute ``sigma_d(0)`` at every
further place if they were included (as in Owen-style scrambling); the paper's finite sum leaves
them out, and so do we. ``K`` is computed with integer arithmetic (no floating ``log``), so
``n = b^m`` gets its ``m + 1`` digits exactly. Points ``n = 1 .. N`` are used (``n = 0`` has no
digits and would be the origin in every coordinate).

Terrain awareness (§2.1): after mapping the points onto the box, every waypoint's height is
raised to at least a safe clearance above the terrain under it::

    Z_safe = max(Z_raw, Z_terrain(x, y) + H_safe),   H_safe = alpha * max terrain height

and then capped at the box's upper z bound (the ceiling). The decision vector is the inner
waypoints flattened ``[x1, y1, z1, x2, y2, z2, ...]`` (see :mod:`planners.path`).
"""

from __future__ import annotations

import functools

import numpy as np

from flightworthy.arrays import frozen
from flightworthy.protocols import Terrain
from planners.optimizer import Bounds


def first_primes(count: int) -> np.ndarray:
    """The first ``count`` primes (2, 3, 5, ...)."""
    return np.array(_first_primes(count), dtype=np.int64)


@functools.cache
def _first_primes(count: int) -> tuple[int, ...]:
    # cached: every (re-)initialization of a swarm asks for the same few bases
    primes: list[int] = []
    candidate = 2
    while len(primes) < count:
        if all(candidate % p for p in primes if p * p <= candidate):
            primes.append(candidate)
        candidate += 1
    return tuple(primes)


def digits(n: int, base: int) -> list[int]:
    """Base-``base`` digits ``a_0, a_1, ..., a_K`` of ``n >= 1``, least significant first."""
    if n < 1:
        raise ValueError("n must be >= 1")
    out = []
    while n:
        n, digit = divmod(n, base)
        out.append(digit)
    return out


def radical_inverse_permuted(indices: np.ndarray, base: int, permutation: np.ndarray) -> np.ndarray:
    """``sum_{k=0}^{K(n)} sigma(a_k) / base^(k+1)`` for each ``n`` in ``indices`` (all ``>= 1``)."""
    n = np.asarray(indices, dtype=np.int64)
    permutation = np.asarray(permutation)
    if n.size == 0:
        return np.zeros(n.shape)
    places, scales = _digit_places(n.reshape(-1, 1), np.array([base], dtype=np.int64), permutation.size)
    return _sum_places(_flat_table(permutation.reshape(1, -1)), places, scales).reshape(n.shape)


def _digit_places(n: np.ndarray, bases: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Where the digits of the column ``n`` (N, 1) sit in a flat table of permutations, and their scales.

    Returns ``places`` (K, N, D): the flat index ``d * width + a_k`` of digit ``a_k`` of ``n`` in
    base ``bases[d]`` (``K`` = the most digits any ``n`` has in any base), or the index of the
    table's trailing 0 for a place beyond ``K(n)``; and ``scales`` (K, D): ``1/b, (1/b)/b, ...``,
    divided in that order as a per-base digit loop does.
    """
    if np.any(n < 1):
        raise ValueError("Halton indices must be >= 1")
    D = bases.size
    beyond = D * width  # the trailing 0 of the flat table
    row_offset = np.arange(D) * width
    remaining = np.broadcast_to(n, (n.shape[0], D)).copy()
    places, scales = [], []
    scale = 1.0 / bases
    for _ in range(_digit_count(int(n.max(initial=0)), int(bases.min(initial=2)))):
        alive = remaining > 0  # the digit a_k exists (k <= K(n))
        remaining, digit = np.divmod(remaining, bases)
        digit += row_offset
        digit[~alive] = beyond
        places.append(digit)
        scales.append(scale)
        scale = scale / bases
    return np.array(places, dtype=np.intp).reshape(-1, n.shape[0], D), np.array(scales, dtype=float).reshape(-1, D)


@functools.lru_cache(maxsize=32)
def _halton_places(start: int, count: int, dimension: int) -> tuple[np.ndarray, np.ndarray]:
    # The digits of the indices do not depend on the permutations: every (re-)initialization of a
    # swarm of one size reuses them, and only the table look-ups remain per call.
    n = np.arange(start, start + count, dtype=np.int64).reshape(-1, 1)
    bases = first_primes(dimension)
    places, scales = _digit_places(n, bases, int(bases[-1]))
    return frozen(places), frozen(scales)


def _flat_table(permutations: np.ndarray) -> np.ndarray:
    """The ``(D, width)`` permutation rows as one flat float table with a trailing 0 (for absent digits)."""
    return np.append(permutations.reshape(-1).astype(float), 0.0)


def _sum_places(table: np.ndarray, places: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """``sum_k sigma(a_k) scale_k``, places added in order from ``k = 0`` (an absent digit adds exactly 0.0)."""
    result = np.zeros(places.shape[1:])
    for place, scale in zip(places, scales):
        result += table[place] * scale
    return result


def _digit_count(n: int, base: int) -> int:
    """Number of base-``base`` digits of ``n`` (0 for ``n = 0``), in integer arithmetic."""
    count = 0
    while n:
        n //= base
        count += 1
    return count


def permuted_halton(count: int, dimension: int, rng: np.random.Generator, *, start: int = 1) -> np.ndarray:
    """``count`` points of the randomly permuted Halton sequence in ``[0, 1)^dimension``.

    One permutation per dimension is drawn from ``rng`` (``rng.permutation(b_d)``), in dimension
    order; the points are ``n = start .. start + count - 1``. All dimensions are expanded together,
    one digit place per pass, with the places and scales of a per-index, per-base digit loop, so
    the values are bitwise those of the paper's finite sum evaluated term by term.
    """
    if count < 0 or dimension < 0:
        raise ValueError(f"count and dimension must be >= 0, got {count} and {dimension}")
    if dimension == 0:
        return np.zeros((count, 0))
    if count == 0:
        return np.zeros((0, dimension))
    bases = first_primes(dimension)
    # sigma_d padded into one (dimension, largest base) table for a single fancy-index lookup
    permutations = np.zeros((dimension, int(bases[-1])), dtype=np.int64)
    for d, b in enumerate(bases):
        permutations[d, : int(b)] = rng.permutation(int(b))
    places, scales = _halton_places(int(start), int(count), int(dimension))
    return _sum_places(_flat_table(permutations), places, scales)


def terrain_safe_heights(
    X: np.ndarray, terrain: Terrain, alpha: float, z_ceiling_m: np.ndarray | float, *, min_margin_m: float = 0.0
) -> np.ndarray:
    """Raise each waypoint's ``z`` to ``terrain + H_safe``, capped at the ceiling.

    ``H_safe = max(alpha * terrain.max_height_m, min_margin_m)`` (the paper's margin, or a minimum
    clearance if that is larger). ``X`` is ``(P, 3k)``; returns a new array. ``z_ceiling_m`` is
    the upper bound of the z coordinates (scalar or ``(k,)``).
    """
    X = np.array(X, dtype=float, copy=True)
    P = X.shape[0]
    waypoints = X.reshape(P, -1, 3)
    h_safe_m = max(alpha * float(terrain.max_height_m), float(min_margin_m))
    ground_m = terrain.height(waypoints[..., 0], waypoints[..., 1])
    waypoints[..., 2] = np.minimum(np.maximum(waypoints[..., 2], ground_m + h_safe_m), z_ceiling_m)
    return waypoints.reshape(P, -1)


def terrain_aware_halton(
    count: int,
    bounds: Bounds,
    terrain: Terrain,
    rng: np.random.Generator,
    *,
    alpha: float,
    min_margin_m: float = 0.0,
    start: int = 1,
) -> np.ndarray:
    """The paper's initial swarm: permuted Halton points on the box, then :func:`terrain_safe_heights`."""
    X = bounds.from_unit_cube(permuted_halton(count, bounds.dimension, rng, start=start))
    if terrain is None:
        return X
    z_upper = bounds.upper.reshape(-1, 3)[:, 2]
    return terrain_safe_heights(X, terrain, alpha, z_upper, min_margin_m=min_margin_m)
