"""flight.paths: the helix's radius, climb and turn, read back through the arc-length reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flight.paths import helix
from flight.reference import reference_from_samples


@pytest.mark.parametrize("gamma_deg", [8.0, -5.0])
def test_helix_turns_and_climbs_as_asked(gamma_deg):
    gamma, radius_m, ramp_m, lead_m, turns = math.radians(gamma_deg), 150.0, 100.0, 200.0, 1.5
    samples = helix(radius_m, flight_path_rad=gamma, turns=turns, lead_in_m=lead_m, ramp_m=ramp_m, start_m=(0.0, 0.0, 300.0))
    reference = reference_from_samples(samples)
    circle_m = turns * 2.0 * math.pi * radius_m
    assert reference.length_m == pytest.approx(2 * lead_m + 2 * ramp_m + circle_m, rel=1e-3)
    # the constant part: 3-D curvature cos(gamma) / radius, climb angle gamma, horizontal radius radius * cos(gamma)
    middle = np.linspace(lead_m + ramp_m + 20.0, lead_m + ramp_m + circle_m - 20.0, 50)
    points = [reference.at(s) for s in middle]
    np.testing.assert_allclose([p.curvature_per_m for p in points], math.cos(gamma) / radius_m, rtol=2e-3)
    np.testing.assert_allclose([p.flight_path_rad for p in points], gamma, atol=1e-3)
    tangent = points[25].tangent[:2] / np.linalg.norm(points[25].tangent[:2])
    centre = points[25].position_m[:2] + radius_m * math.cos(gamma) * np.array([-tangent[1], tangent[0]])  # to the left
    horizontal = np.hypot(*(np.array([p.position_m[:2] for p in points]) - centre).T)
    np.testing.assert_allclose(horizontal, radius_m * math.cos(gamma), rtol=5e-3)
    # straight and level at both ends; the course turns turns x 360 deg plus the two half-ramps
    assert samples[0, 2] == 300.0 and samples[1, 2] == pytest.approx(300.0)
    assert samples[-1, 2] - samples[-2, 2] == pytest.approx(0.0, abs=1e-9)
    heading = np.unwrap(np.arctan2(np.diff(samples[:, 1]), np.diff(samples[:, 0])))
    assert heading[-1] - heading[0] == pytest.approx(2.0 * math.pi * turns + ramp_m / radius_m, rel=1e-3)


def test_helix_turns_right_when_asked():
    left = helix(150.0, flight_path_rad=0.1, turns=0.5, lead_in_m=50.0, ramp_m=50.0)
    right = helix(150.0, flight_path_rad=0.1, turns=0.5, lead_in_m=50.0, ramp_m=50.0, left=False)
    np.testing.assert_allclose(right[:, 1], -left[:, 1], atol=1e-9)
    np.testing.assert_allclose(right[:, [0, 2]], left[:, [0, 2]], atol=1e-9)
