"""The reference path (flight/reference.py): curvature and tangents of a circle, a monotone windowed projection,
and the scalar lookup equal to the vectorized one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flight import codegen, nearest
from flight.paths import circle_with_entry, s_curve_climb, straight_line
from flight.reference import Reference, reference_from_samples

FIELDS = ("s_m", "position_m", "tangent", "curvature_per_m", "horizontal_curvature_per_m", "flight_path_rad",
          "course_rad")



# -- reference --------------------------------------------------------------------------------
def test_reference_of_a_circle_has_its_curvature_and_unit_tangents():
    theta = np.linspace(0.0, 1.5 * np.pi, 100)
    samples = np.column_stack([400 * np.cos(theta), 400 * np.sin(theta), 200 + 20 * theta])
    ref = reference_from_samples(samples)
    inner = ref.at(np.linspace(50, ref.length_m - 50, 50))
    climb = 20.0 / 400.0
    assert np.allclose(inner.curvature_per_m, 1 / (400 * (1 + climb**2)), rtol=1e-3)
    assert np.allclose(inner.horizontal_curvature_per_m, 1 / 400, rtol=1e-3)
    assert np.allclose(np.linalg.norm(inner.tangent, axis=1), 1.0)
    assert np.allclose(inner.flight_path_rad, math.atan(climb), atol=1e-4)
    assert ref.length_m == pytest.approx(1.5 * np.pi * 400 * math.hypot(1, climb), rel=1e-4)


def test_projection_is_monotone_and_signs_left_and_up():
    ref = reference_from_samples(straight_line(1000.0, start_m=(0, 0, 100)))
    p = ref.project((300.0, 5.0, 98.0))
    assert p.s_m == pytest.approx(300.0) and p.lateral_m == pytest.approx(5.0) and p.vertical_m == pytest.approx(-2.0)
    # A loop passing near its own start: the windowed projection does not jump back.
    loop = circle_with_entry(300.0, lead_in_m=50.0, ramp_m=100.0, turns=1.0, start_m=(0, 0, 100))
    lref = reference_from_samples(loop)
    s = 0.0
    for q in lref.position_m[::40]:
        s_new = lref.project(q, s, window_m=100.0).s_m
        assert s_new >= s
        s = s_new
    assert s > 0.95 * lref.length_m


def test_scalar_reference_lookup_equals_the_vectorized_one():
    reference = reference_from_samples(s_curve_climb(650.0))
    arc_lengths = np.concatenate([[-5.0, 0.0, 0.2], np.linspace(1.0, reference.length_m, 37),
                                  [reference.length_m + 3.0]])
    vectorized = reference.at(arc_lengths)
    for k, s in enumerate(arc_lengths):
        scalar = reference.at(float(s))
        for name in FIELDS:
            assert np.allclose(getattr(scalar, name), getattr(vectorized, name)[k], rtol=0, atol=1e-12), (s, name)
    assert np.isclose(np.linalg.norm(reference.at(123.4).tangent), 1.0)


def test_sequence_projection_equals_one_projection_per_row_even_across_a_jump():
    reference = reference_from_samples(circle_with_entry(300.0, lead_in_m=50.0, ramp_m=100.0, turns=1.0,
                                                         start_m=(0, 0, 100)))
    rng = np.random.default_rng(3)
    s_true = np.concatenate([np.linspace(0.0, 600.0, 120), np.linspace(900.0, reference.length_m + 20.0, 60)])
    positions = reference.at(np.minimum(s_true, reference.length_m)).position_m + rng.normal(0.0, 8.0, (180, 3))
    window_m = 170.0
    expected, s = [], 0.0
    for p in positions:  # row 120 lies 300 m ahead of row 119: beyond the window of the batch
        projection = reference.project(p, s, window_m)
        expected.append((projection.s_m, projection.distance_m, projection.lateral_m, projection.vertical_m,
                         *projection.point_m))
        s = projection.s_m
    expected = np.array(expected)
    got, s = [], 0.0
    for batch in np.array_split(positions, 9):
        arc = reference.project_sequence_s(batch, s, window_m)
        offsets = reference.offsets(batch, arc)
        got.append(np.column_stack([arc, offsets["distance_m"], offsets["lateral_m"], offsets["vertical_m"],
                                    offsets["point_m"]]))
        s = arc[-1]
    got = np.vstack(got)
    assert np.array_equal(got[:, 0], expected[:, 0])  # the arc lengths bit for bit
    assert np.allclose(got[:, 1:], expected[:, 1:], rtol=0.0, atol=1e-9)


def test_samples_closer_than_5_cm_are_merged_and_a_single_point_is_refused():
    from flight.reference import distinct_samples

    line = np.column_stack([np.linspace(0.0, 100.0, 11), np.zeros(11), np.full(11, 50.0)])
    noisy = np.insert(line, [3, 3, 7], line[[2, 2, 6]] + 1e-6, axis=0)  # near-repeats of samples 2 and 6
    assert len(distinct_samples(noisy)) == len(line)
    a, b = reference_from_samples(line), reference_from_samples(noisy)
    assert a.length_m == pytest.approx(b.length_m, abs=1e-4)
    assert np.max(np.abs(b.curvature_per_m)) < 1e-6
    dense = np.column_stack([np.linspace(0.0, 10.0, 1001), np.zeros(1001), np.zeros(1001)])  # 1 cm apart
    legs = np.linalg.norm(np.diff(distinct_samples(dense), axis=0), axis=1)  # tiny steps add up to legs
    assert np.all(legs >= 0.05) and np.all(legs < 0.07) and legs.sum() > 9.9
    with pytest.raises(ValueError, match="at least two distinct samples"):
        distinct_samples(np.tile([1.0, 2.0, 3.0], (5, 1)) + 1e-3 * np.arange(5)[:, None])


def test_the_compiled_search_gives_the_numpy_searchs_numbers(monkeypatch):
    if nearest.library() is None:
        pytest.skip("no C compiler here: the numpy search is the only one")
    reference = reference_from_samples(circle_with_entry(300.0, lead_in_m=50.0, ramp_m=100.0, turns=1.0,
                                                         start_m=(0, 0, 100)))
    rng = np.random.default_rng(5)
    positions = reference.at(rng.uniform(-20.0, reference.length_m + 20.0, 400)).position_m + rng.normal(0, 15, (400, 3))
    starts = rng.uniform(0.0, reference.length_m, 400)
    compiled = [(reference.project_s(p, s0, 170.0), reference.project_s(p, s0), reference.project(p, s0, 90.0))
                for p, s0 in zip(positions, starts)]
    sequence = reference.project_sequence_s(positions, 12.0, 170.0)
    arc = np.concatenate([[0.0, reference.length_m], rng.uniform(0.0, reference.length_m, 40)])
    rows = reference.rows_at(arc, out=np.empty((len(arc), 9)))
    monkeypatch.setattr(Reference, "_compiled", lambda self: None)  # the numpy and Python code
    assert np.array_equal(rows, reference.rows_at(arc))
    plain = [(reference.project_s(p, s0, 170.0), reference.project_s(p, s0), reference.project(p, s0, 90.0))
             for p, s0 in zip(positions, starts)]
    assert [(a, b, c.s_m, c.lateral_m, c.point_m) for a, b, c in compiled] == \
        [(a, b, c.s_m, c.lateral_m, c.point_m) for a, b, c in plain]  # bit for bit
    assert np.array_equal(sequence, reference.project_sequence_s(positions, 12.0, 170.0))


def test_without_a_c_compiler_the_search_runs_in_numpy(monkeypatch):
    nearest.library.cache_clear()
    monkeypatch.setattr(codegen, "c_compiler", lambda: None)
    try:
        assert nearest.library() is None
        reference = reference_from_samples(straight_line(1000.0, start_m=(0, 0, 100)))
        assert reference._compiled() is None
        assert reference.project_s((300.0, 5.0, 98.0), 290.0, 170.0) == pytest.approx(300.0)
        assert reference.project_sequence_s(np.array([[300.0, 5.0, 98.0], [310.0, 5.0, 98.0]]), 290.0, 170.0) \
            == pytest.approx([300.0, 310.0])
    finally:
        nearest.library.cache_clear()  # the next user builds (or finds) the compiled one again
