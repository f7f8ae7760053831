"""The vectorized IPSO pieces agree bitwise with plain per-index / per-term formulas of the paper (§2)."""

from __future__ import annotations

import numpy as np

from planners.halton import digits, first_primes, permuted_halton


def _reference_radical_inverse(n: int, base: int, sigma) -> float:
    # the paper's finite sum, one index at a time, places added in order
    total, scale = 0.0, 1.0 / base
    for a_k in digits(n, base):
        total += sigma[a_k] * scale
        scale /= base
    return total


def test_vectorized_permuted_halton_is_bitwise_the_per_index_digit_sum():
    start, count, dimension = 7, 130, 14  # indices across several digit counts; bases up to 43
    P = permuted_halton(count, dimension, np.random.default_rng(21), start=start)
    rng = np.random.default_rng(21)
    sigmas = [rng.permutation(int(b)) for b in first_primes(dimension)]
    expected = [[_reference_radical_inverse(n, int(b), s) for b, s in zip(first_primes(dimension), sigmas)] for n in range(start, start + count)]
    assert np.array_equal(P, np.array(expected))
