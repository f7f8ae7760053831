"""Flyability as a probability (pipeline/flyability/probability.py): the Wilson interval, the plan's verdict
rule and the worst flight."""

from __future__ import annotations

import math

import pytest

from pipeline.flyability.probability import (
    FlightOutcome,
    FlyabilityEstimate,
    flight_folder,
    verdict_of,
    wilson_interval,
    worst_key,
)
from pipeline.flyability.verdict import FLYABLE, NOT_FLYABLE

# Newcombe (1998), doi:10.1002/(SICI)1097-0258(19980430)17:8<857::AID-SIM777>3.0.CO;2-E, Table II, method 3
# (the Wilson score interval without continuity correction), to the four decimals printed there
NEWCOMBE_TABLE_II = {(81, 263): (0.2553, 0.3662), (15, 148): (0.0624, 0.1605), (0, 20): (0.0, 0.1611), (1, 29): (0.0061, 0.1718)}


@pytest.mark.parametrize("counts", list(NEWCOMBE_TABLE_II))
def test_the_wilson_interval_matches_newcombes_table(counts):
    low, high = wilson_interval(*counts)
    expected_low, expected_high = NEWCOMBE_TABLE_II[counts]
    assert (round(low, 4), round(high, 4)) == (expected_low, expected_high)


@pytest.mark.parametrize(("successes", "trials"), [(1, 5), (4, 5), (3, 10), (7, 9), (500, 1000), (1, 1000), (999, 1000)])
def test_the_ends_of_the_wilson_interval_are_where_the_score_statistic_is_z(successes, trials):
    """Wilson's definition (1927, doi:10.1080/01621459.1927.10502953): the p with |k - n p| = z sqrt(n p (1 - p))."""
    z = 1.959963984540054
    for p in wilson_interval(successes, trials):
        assert abs(successes - trials * p) == pytest.approx(z * math.sqrt(trials * p * (1.0 - p)), rel=1e-9)


def test_the_wilson_interval_at_none_and_all():
    assert wilson_interval(0, 5) == (0.0, pytest.approx(0.4345, abs=5e-5))
    assert wilson_interval(5, 5) == (pytest.approx(0.5655, abs=5e-5), 1.0)
    assert wilson_interval(1, 1) == (pytest.approx(0.2065, abs=5e-5), 1.0)
    low, high = wilson_interval(10, 10)
    assert low < 10 / 10 == high  # the point estimate 1 is inside, the interval is not a point


@pytest.mark.parametrize(("successes", "trials"), [(1, 0), (-1, 5), (6, 5)])
def test_impossible_counts_are_refused(successes, trials):
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(successes, trials)


def test_the_verdict_rule():
    assert verdict_of(5, 5) == FLYABLE and verdict_of(4, 5) == NOT_FLYABLE  # default: every flight
    assert verdict_of(9, 10, 0.9) == FLYABLE and verdict_of(8, 10, 0.9) == NOT_FLYABLE
    assert verdict_of(7, 10, 0.7) == FLYABLE  # 0.7 * 10 is 7.000000000000001 in floats: the rule compares 7/10 with 0.7
    assert verdict_of(1, 1, 0.01) == FLYABLE and verdict_of(0, 1, 0.01) == NOT_FLYABLE  # one flight: as always
    for bad in (0.0, -0.1, 1.5):
        with pytest.raises(ValueError, match="min_p_flyable"):
            verdict_of(1, 2, bad)


def _flight(index: int, verdict: str = FLYABLE, termination: str = "goal_reached", violation_s: float = 0.0, cross_m: float = 1.0):
    return FlightOutcome(index=index, seed=100 + index, verdict=verdict, termination=termination,
                         sustained_violation_s=violation_s, cross_track_max_m=cross_m, reasons=(f"reason {index}",))


def test_the_worst_flight_is_ranked_by_verdict_end_violation_time_and_cross_track():
    flyable_wide = _flight(0, cross_m=9.0)
    flyable = _flight(1, cross_m=2.0)
    short_violation = _flight(2, NOT_FLYABLE, violation_s=1.2)
    long_violation = _flight(3, NOT_FLYABLE, violation_s=4.0)
    crashed = _flight(4, NOT_FLYABLE, termination="terrain_strike", violation_s=0.2)
    order = [crashed, long_violation, short_violation, flyable_wide, flyable]
    assert sorted(reversed(order), key=worst_key) == order
    assert min([_flight(5, NOT_FLYABLE, violation_s=1.0), _flight(6, NOT_FLYABLE, violation_s=1.0)], key=worst_key).index == 5


def test_an_estimate_gives_p_its_interval_the_verdict_and_the_worst_flights_reasons():
    flights = (_flight(0), _flight(1, NOT_FLYABLE, violation_s=2.5), _flight(2), _flight(3), _flight(4))
    estimate = FlyabilityEstimate(flights)
    assert (estimate.count, estimate.flyable, estimate.p_flyable) == (5, 4, 0.8)
    assert estimate.interval == wilson_interval(4, 5)
    assert estimate.verdict == NOT_FLYABLE and estimate.worst.index == 1
    assert FlyabilityEstimate(flights, min_p_flyable=0.8).verdict == FLYABLE
    reasons = estimate.reasons()
    assert reasons[0] == "P(FLYABLE) = 0.80 (4 of 5 flights), 95 % Wilson interval 0.38–0.96; FLYABLE only if every flight is"
    assert reasons[1:] == ("worst flight (seed-1, seed 101): reason 1",)
    record = estimate.to_dict()
    assert record["flights"] == 5 and record["flyable"] == 4 and record["verdict"] == NOT_FLYABLE
    assert (record["interval"]["low"], record["interval"]["high"]) == wilson_interval(4, 5)
    assert record["worst"]["folder"] == flight_folder(1) == "flights/seed-1"
    assert [f["index"] for f in record["seeds"]] == [0, 1, 2, 3, 4]
    with pytest.raises(ValueError):
        FlyabilityEstimate(())
