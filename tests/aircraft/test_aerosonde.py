"""The project's Aerosonde UAV model (aircraft/airframes/aerosonde/) flies as its published numbers predict.

Data: Beard & McLain, *Small Unmanned Aircraft: Theory and Practice*, Princeton UP 2012
(doi:10.1515/9781400840601), second-edition Aerosonde parameter set, as cited in aerosonde.xml.
The constants below are an independent transcription of that table: the tests compare JSBSim's
behaviour with what the book's equations predict from them (trim, spiral mode, turn radius).
Real JSBSim throughout.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from aircraft import jsbsim_adapter as js
from aircraft.airframe import load_airframe
from aircraft.jsbsim_plant import JSBSimPlant
from aircraft.types import Command, InitialCondition
from tests.helpers.plants import Flat

pytestmark = pytest.mark.jsbsim

FT_M = 0.3048
SLUG_KG = 14.5939029
SLUGFT2_KGM2 = SLUG_KG * FT_M**2
LBF_N = 4.4482216

# Beard & McLain, 2nd-edition Aerosonde parameters (Appendix E; see aerosonde.xml).
MASS_KG = 11.0
JX, JY, JZ, JXZ = 0.8244, 1.135, 1.759, 0.1204
S_M2, B_M, C_M, E_OSWALD = 0.55, 2.8956, 0.18994, 0.9
AR = B_M**2 / S_M2
CL0, CL_A, CL_DE = 0.23, 5.61, 0.13
CD0, CD_DE = 0.043, 0.0135
CM0, CM_A, CM_DE = 0.0135, -2.74, -0.99
CY_B, CL_B, CL_P, CL_R = -0.98, -0.13, -0.51, 0.25
CN_B, CN_P, CN_R = 0.073, 0.069, -0.095
D_PROP_M = 20 * 0.0254
CT = (0.09357, -0.06044, -0.1079)  # C_T0, C_T1, C_T2 of J
CQ = (0.005230, 0.004970, -0.01664)  # C_Q0, C_Q1, C_Q2 of J
RATED_POWER_W = 1200.0
ELEVATOR_MAX_RAD = math.radians(30.0)

AIRFRAME = load_airframe("aerosonde")
CRUISE_MPS = AIRFRAME.margins.cruise_speed_mps
ALTITUDES_M = (500.0, 2000.0)


def _trimmed_fdm(altitude_m: float, airspeed_mps: float = CRUISE_MPS, flight_path_rad: float = 0.0):
    fdm = js.create_fdm(AIRFRAME.jsbsim_model, AIRFRAME.model_dir, 1.0 / 120.0)
    initial = InitialCondition(np.array([0.0, 0.0, altitude_m]), 0.0, flight_path_rad, airspeed_mps)
    js.set_initial_condition(fdm, initial, js.GeodeticReference(), 0.0)
    js.trim(fdm, f"at {airspeed_mps} m/s, {altitude_m} m")
    return fdm


def _fly(altitude_m: float, command: Command, duration_s: float):
    """(t, x, y, flight path, roll, ground speed) arrays of a flight under the airframe's autopilot."""
    plant = JSBSimPlant(AIRFRAME, Flat())
    state = plant.reset(InitialCondition(np.array([0.0, 0.0, altitude_m]), 0.0, 0.0, CRUISE_MPS), seed=0)
    rows = []
    for _ in range(int(round(duration_s / plant.dt_s))):
        state = plant.step(command)
        assert plant.termination is None
        rows.append((state.t_s, *state.position_m[:2], state.flight_path_rad, state.roll_rad, state.ground_speed_mps))
    plant.close()
    return np.array(rows).T


@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")  # get_J returns a numpy matrix
def test_mass_geometry_and_cruise_are_a_small_uav_read_from_the_model():
    fdm = _trimmed_fdm(500.0)
    mass_kg = fdm["inertia/mass-slugs"] * SLUG_KG
    assert 2.0 <= mass_kg <= 15.0
    assert mass_kg == pytest.approx(MASS_KG, rel=1e-6)
    assert 18.0 <= CRUISE_MPS <= 30.0
    assert fdm["velocities/vt-fps"] * FT_M == pytest.approx(CRUISE_MPS, rel=1e-6)
    assert fdm["metrics/Sw-sqft"] * FT_M**2 == pytest.approx(S_M2, rel=1e-6)
    assert fdm["metrics/bw-ft"] * FT_M == pytest.approx(B_M, rel=1e-6)
    assert fdm["metrics/cbarw-ft"] * FT_M == pytest.approx(C_M, rel=1e-6)
    # Body-axis inertia matrix [[Jx, 0, -Jxz], [0, Jy, 0], [-Jxz, 0, Jz]] (book eq. 3.13).
    inertia = np.asarray(fdm.get_mass_balance().get_J()) * SLUGFT2_KGM2
    expected = np.array([[JX, 0.0, -JXZ], [0.0, JY, 0.0], [-JXZ, 0.0, JZ]])
    np.testing.assert_allclose(inertia, expected, rtol=2e-4, atol=1e-9)  # JSBSim rounds its kg m^2 factor


def _predicted_level_trim(airspeed_mps: float, rho_kgm3: float, g_mps2: float):
    """alpha, elevator (rad) and throttle for level flight from the book's equations (thrust on body x)."""
    q_pa = 0.5 * rho_kgm3 * airspeed_mps**2
    weight_n = MASS_KG * g_mps2

    def residuals(unknowns):
        alpha, elevator, rev_per_s = unknowns
        j = airspeed_mps * math.cos(alpha) / (rev_per_s * D_PROP_M)  # axial inflow, as JSBSim's propeller
        thrust = rho_kgm3 * rev_per_s**2 * D_PROP_M**4 * (CT[0] + CT[1] * j + CT[2] * j * j)
        cl_linear = CL0 + CL_A * alpha
        lift = q_pa * S_M2 * (cl_linear + CL_DE * elevator)
        drag = q_pa * S_M2 * (CD0 + cl_linear**2 / (math.pi * E_OSWALD * AR) + CD_DE * abs(elevator))
        return (
            lift + thrust * math.sin(alpha) - weight_n,
            thrust * math.cos(alpha) - drag,
            CM0 + CM_A * alpha + CM_DE * elevator,
        )

    alpha, elevator, n = fsolve(residuals, (0.05, -0.1, 80.0), xtol=1e-12)
    j = airspeed_mps * math.cos(alpha) / (n * D_PROP_M)
    power_w = rho_kgm3 * n**3 * D_PROP_M**5 * 2.0 * math.pi * (CQ[0] + CQ[1] * j + CQ[2] * j * j)
    return alpha, elevator, power_w / RATED_POWER_W


@pytest.mark.parametrize("altitude_m", ALTITUDES_M)
def test_level_trim_at_cruise_matches_the_books_equations(altitude_m):
    fdm = _trimmed_fdm(altitude_m)
    rho = fdm["atmosphere/rho-slugs_ft3"] * SLUG_KG / FT_M**3
    g = fdm["accelerations/gravity-ft_sec2"] * FT_M
    alpha, elevator, throttle = _predicted_level_trim(CRUISE_MPS, rho, g)
    assert fdm["aero/alpha-rad"] == pytest.approx(alpha, abs=math.radians(0.05))
    assert fdm["fcs/elevator-pos-rad"] == pytest.approx(elevator, abs=math.radians(0.1))
    assert fdm["fcs/throttle-cmd-norm"] == pytest.approx(throttle, rel=0.01)
    assert abs(fdm["fcs/elevator-pos-rad"]) < 0.8 * ELEVATOR_MAX_RAD  # authority left to manoeuvre
    assert abs(fdm["attitude/phi-deg"]) < 0.2 and abs(fdm["aero/beta-deg"]) < 0.05


@pytest.mark.parametrize("altitude_m", ALTITUDES_M)
def test_hands_off_after_trim_stays_steady_for_30_s(altitude_m):
    fdm = _trimmed_fdm(altitude_m)
    h0, v0, theta0, psi0 = (fdm[p] for p in ("position/h-sl-ft", "velocities/vt-fps", "attitude/theta-rad", "attitude/psi-rad"))
    worst = dict(h=0.0, v=0.0, phi=0.0, theta=0.0, psi=0.0)
    for _ in range(30 * 120):
        fdm.run()
        worst["h"] = max(worst["h"], abs(fdm["position/h-sl-ft"] - h0) * FT_M)
        worst["v"] = max(worst["v"], abs(fdm["velocities/vt-fps"] - v0) * FT_M)
        worst["phi"] = max(worst["phi"], abs(fdm["attitude/phi-rad"]))
        worst["theta"] = max(worst["theta"], abs(fdm["attitude/theta-rad"] - theta0))
        worst["psi"] = max(worst["psi"], abs(math.remainder(fdm["attitude/psi-rad"] - psi0, 2 * math.pi)))
    assert worst["h"] < 0.5
    assert worst["v"] < 0.05
    assert worst["phi"] < math.radians(0.5)
    assert worst["theta"] < math.radians(0.1)
    assert worst["psi"] < math.radians(0.5)


def _book_spiral_eigenvalue(airspeed_mps: float, alpha_rad: float, rho_kgm3: float, g_mps2: float) -> float:
    """Unstable real root of the book's linear lateral model (Beard & McLain eq. 5.43, level trim)."""
    gam = JX * JZ - JXZ**2
    g3, g4, g8 = JZ / gam, JXZ / gam, JX / gam
    cp = [g3 * a + g4 * b for a, b in ((CL_B, CN_B), (CL_P, CN_P), (CL_R, CN_R))]
    cr = [g4 * a + g8 * b for a, b in ((CL_B, CN_B), (CL_P, CN_P), (CL_R, CN_R))]
    u, w, theta = airspeed_mps * math.cos(alpha_rad), airspeed_mps * math.sin(alpha_rad), alpha_rad
    k_v, k_rate = rho_kgm3 * S_M2 * B_M * airspeed_mps / 2.0, rho_kgm3 * airspeed_mps * S_M2 * B_M**2 / 4.0
    a = np.array(
        [
            [rho_kgm3 * S_M2 * airspeed_mps * CY_B / (2 * MASS_KG), w, -u, g_mps2 * math.cos(theta), 0.0],
            [k_v * cp[0], k_rate * cp[1], k_rate * cp[2], 0.0, 0.0],
            [k_v * cr[0], k_rate * cr[1], k_rate * cr[2], 0.0, 0.0],
            [0.0, 1.0, math.tan(theta), 0.0, 0.0],
            [0.0, 0.0, 1.0 / math.cos(theta), 0.0, 0.0],
        ]
    )
    eig = np.linalg.eigvals(a)
    real = eig[(np.abs(eig.imag) < 1e-9) & (eig.real > 1e-6)].real
    assert real.size == 1
    return float(real[0])


def test_hands_off_spiral_mode_diverges_at_the_rate_the_book_predicts():
    """The book's derivatives give an unstable spiral (Cl_beta Cn_r < Cn_beta Cl_r); JSBSim must match its rate."""
    fdm = _trimmed_fdm(500.0)
    rho = fdm["atmosphere/rho-slugs_ft3"] * SLUG_KG / FT_M**3
    g = fdm["accelerations/gravity-ft_sec2"] * FT_M
    predicted = _book_spiral_eigenvalue(CRUISE_MPS, fdm["aero/alpha-rad"], rho, g)
    aileron0 = fdm["fcs/aileron-cmd-norm"]
    t, roll = [], []
    for i in range(20 * 120):
        fdm["fcs/aileron-cmd-norm"] = aileron0 + (0.02 if i < 12 else 0.0)  # 0.1 s pulse, then hands off
        fdm.run()
        t.append(fdm.get_sim_time())
        roll.append(fdm["attitude/phi-rad"])
    t, roll = np.array(t), np.abs(np.array(roll))
    # Dutch roll (time constant ~1 s) has died out after 5 s; the bank stays below ~3 deg, where
    # the linear model holds (larger banks change speed and descent and slow the divergence).
    window = t > 5.0
    assert roll[window].max() < math.radians(5.0)
    measured = np.polyfit(t[window], np.log(roll[window]), 1)[0]
    assert measured == pytest.approx(predicted, rel=0.10)


@pytest.mark.parametrize("altitude_m", ALTITUDES_M)
def test_commanded_30_degree_turn_has_the_coordinated_turn_radius(altitude_m):
    t, x, y, _, roll, speed = _fly(altitude_m, Command(math.radians(30.0), 0.0, CRUISE_MPS), 45.0)
    steady = t > 15.0
    xs, ys = x[steady], y[steady]
    # Algebraic (Kasa) circle fit: x^2 + y^2 = 2 a x + 2 b y + c.
    a, b, c = np.linalg.lstsq(np.column_stack([2 * xs, 2 * ys, np.ones_like(xs)]), xs**2 + ys**2, rcond=None)[0]
    radius_m = math.sqrt(c + a * a + b * b)
    bank = float(np.mean(roll[steady]))
    assert bank == pytest.approx(math.radians(30.0), abs=math.radians(0.5))
    predicted_m = float(np.mean(speed[steady])) ** 2 / (9.80665 * math.tan(bank))
    assert radius_m == pytest.approx(predicted_m, rel=0.03)


@pytest.mark.parametrize("altitude_m", ALTITUDES_M)
def test_commanded_5_degree_climb_is_held_within_half_a_degree(altitude_m):
    t, _, _, flight_path, roll, _ = _fly(altitude_m, Command(0.0, math.radians(5.0), CRUISE_MPS), 20.0)
    settled = t > 8.0
    assert np.max(np.abs(flight_path[settled] - math.radians(5.0))) < math.radians(0.5)
    assert np.max(np.abs(roll)) < math.radians(1.0)
