"""Fixed-step RK4 with the input held over the step (plant_sim.integrate) and the Plant wrapper."""

from __future__ import annotations

import numpy as np
import pytest

from plant_sim.disturbance import Disturbance, paper_disturbance, zero_disturbance
from plant_sim.integrate import rk4_step
from plant_sim.model import AUVParams, body_acceleration, kinematics, kinematics_inverse
from plant_sim.plant import Plant

P = AUVParams()
#: Quadratic damping |sigma| sigma is only C^1 at sigma = 0; with it removed the vector field is
#: smooth, so the integrator's order is visible whatever the trajectory does.
P_SMOOTH = AUVParams(X_uu=0.0, Y_vv=0.0, Z_ww=0.0, M_qq=0.0, N_rr=0.0)

ETA0 = np.array([[0.0, 0.0, 0.0, 0.3, 0.2], [1.0, -2.0, 3.0, -0.2, -1.0]])
SIGMA0 = np.array([[1.0, -0.5, 0.4, 0.2, -0.3], [-0.4, 0.3, -0.2, -0.1, 0.25]])
TAU = np.array([[60.0, -200.0, 150.0, 70.0, 40.0], [-30.0, 80.0, 20.0, -15.0, 10.0]])


def integrate(
    p: AUVParams,
    dt: float,
    T: float,
    tau: np.ndarray,
    dist: Disturbance = paper_disturbance,
) -> tuple[np.ndarray, np.ndarray]:
    eta, sigma = ETA0, SIGMA0
    for k in range(round(T / dt)):
        eta, sigma = rk4_step(p, k * dt, eta, sigma, tau, dist, dt)
    return eta, sigma


def test_global_error_is_fourth_order() -> None:
    T = 4.0
    ref_eta, ref_sigma = integrate(P_SMOOTH, 0.4 / 64, T, TAU)
    dts = (0.2, 0.1, 0.05)
    errs = []
    for dt in dts:
        eta, sigma = integrate(P_SMOOTH, dt, T, TAU)
        errs.append(max(np.abs(eta - ref_eta).max(), np.abs(sigma - ref_sigma).max()))
    ratios = [errs[i] / errs[i + 1] for i in range(len(errs) - 1)]
    assert all(12.0 <= r <= 20.0 for r in ratios), (errs, ratios)


def test_local_error_is_fifth_order() -> None:
    def one_step_error(dt: float) -> float:
        e, s = rk4_step(P_SMOOTH, 0.3, ETA0, SIGMA0, TAU, paper_disturbance, dt)
        er, sr = rk4_step(P_SMOOTH, 0.3, ETA0, SIGMA0, TAU, paper_disturbance, dt, substeps=64)
        return max(np.abs(e - er).max(), np.abs(s - sr).max())

    errs = [one_step_error(dt) for dt in (0.8, 0.4, 0.2)]
    ratios = [errs[i] / errs[i + 1] for i in range(len(errs) - 1)]
    assert all(26.0 <= r <= 38.0 for r in ratios), (errs, ratios)


def test_time_dependent_forcing_exact_solution() -> None:
    """Pure surge under F cos(w t), no damping, no restoring: u = F sin(w t)/(w m11) and
    x = F (1 - cos(w t))/(w^2 m11). Checks that the disturbance is sampled at t, t+h/2, t+h."""
    p = AUVParams(X_u=0.0, X_uu=0.0, BG=0.0)
    m11 = p.mass_diag[0]
    F, w = 50.0, 2.0

    a_cos = np.zeros((1, 5))
    a_cos[0, 0] = F
    dist = Disturbance(freqs=np.array([w]), const=np.zeros(5), a_sin=np.zeros((1, 5)),
                       a_cos=a_cos)
    np.testing.assert_allclose(dist(0.7), [F * np.cos(w * 0.7), 0, 0, 0, 0], rtol=1e-15)

    T = 3.0
    errs = []
    for dt in (0.1, 0.05, 0.025):
        eta, sigma = np.zeros((1, 5)), np.zeros((1, 5))
        for k in range(round(T / dt)):
            eta, sigma = rk4_step(p, k * dt, eta, sigma, np.zeros((1, 5)), dist, dt)
        u_exact = F * np.sin(w * T) / (w * m11)
        x_exact = F * (1.0 - np.cos(w * T)) / (w * w * m11)
        np.testing.assert_allclose(sigma[0, 1:], 0.0, atol=0)
        np.testing.assert_allclose(eta[0, 1:], 0.0, atol=0)
        errs.append(max(abs(sigma[0, 0] - u_exact), abs(eta[0, 0] - x_exact)))
    assert errs[0] < 1e-5
    ratios = [errs[i] / errs[i + 1] for i in range(len(errs) - 1)]
    assert all(12.0 <= r <= 20.0 for r in ratios), (errs, ratios)


@pytest.mark.parametrize("substeps", [2, 3, 5])
def test_substeps_equal_repeated_short_steps(substeps: int) -> None:
    t, dt = 7.3, 0.3
    eta_s, sigma_s = rk4_step(P, t, ETA0, SIGMA0, TAU, paper_disturbance, dt, substeps=substeps)
    eta, sigma = ETA0, SIGMA0
    h = dt / substeps
    for s in range(substeps):
        eta, sigma = rk4_step(P, t + s * h, eta, sigma, TAU, paper_disturbance, h)
    np.testing.assert_allclose(eta_s, eta, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(sigma_s, sigma, rtol=1e-13, atol=1e-13)


def test_inputs_are_not_mutated() -> None:
    eta, sigma, tau = ETA0.copy(), SIGMA0.copy(), TAU.copy()
    rk4_step(P, 0.0, eta, sigma, tau, paper_disturbance, 0.1, substeps=3)
    rk4_step(P, 0.0, eta, sigma, tau, paper_disturbance, 0.1, substeps=2, earth_input=True)
    np.testing.assert_array_equal(eta, ETA0)
    np.testing.assert_array_equal(sigma, SIGMA0)
    np.testing.assert_array_equal(tau, TAU)


def test_a_callable_input_is_refused() -> None:
    with pytest.raises(TypeError):
        rk4_step(P, 0.0, ETA0, SIGMA0, lambda e: TAU, paper_disturbance, 0.1)


def _rk4_earth_input_by_hand(eta: np.ndarray, sigma: np.ndarray, u_eq: np.ndarray, t: float,
                             h: float) -> tuple[np.ndarray, np.ndarray]:
    """Classical RK4 written out, the wrench M R(eta)^-1 u_eq evaluated at each stage's pose."""
    def f(e: np.ndarray, s: np.ndarray, ts: float) -> tuple[np.ndarray, np.ndarray]:
        tau = P.mass_diag * kinematics_inverse(e, u_eq)
        return kinematics(e, s), body_acceleration(P, e, s, tau, paper_disturbance(ts))

    k1 = f(eta, sigma, t)
    k2 = f(eta + h / 2 * k1[0], sigma + h / 2 * k1[1], t + h / 2)
    k3 = f(eta + h / 2 * k2[0], sigma + h / 2 * k2[1], t + h / 2)
    k4 = f(eta + h * k3[0], sigma + h * k3[1], t + h)
    return (eta + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            sigma + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]))


def test_earth_input_is_rerotated_at_each_stage_pose() -> None:
    u_eq = TAU / P.mass_diag
    e, s = rk4_step(P, 0.4, ETA0, SIGMA0, u_eq, paper_disturbance, 0.1, earth_input=True)
    er, sr = _rk4_earth_input_by_hand(ETA0, SIGMA0, u_eq, 0.4, 0.1)
    np.testing.assert_allclose(e, er, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(s, sr, rtol=1e-13, atol=1e-13)
    # holding the wrench of the starting pose instead is measurably different
    tau0 = P.mass_diag * kinematics_inverse(ETA0, u_eq)
    e0, _ = rk4_step(P, 0.4, ETA0, SIGMA0, tau0, paper_disturbance, 0.1)
    assert np.abs(e0 - e).max() > 1e-6


def test_zero_state_zero_input_is_equilibrium() -> None:
    eta = np.zeros((2, 5))
    eta[:, :3] = [[1.0, 2.0, 3.0], [-1.0, 0.0, 5.0]]
    e, s = rk4_step(P, 0.0, eta, np.zeros((2, 5)), np.zeros((2, 5)), zero_disturbance, 0.1)
    np.testing.assert_array_equal(e, eta)
    np.testing.assert_array_equal(s, np.zeros((2, 5)))


# --- Plant: zero-order hold of the last delivered input ------------------------------------


def test_plant_wrench_step_equals_rk4_with_held_wrench() -> None:
    dt = 0.01
    plant = Plant(P, ETA0, SIGMA0, paper_disturbance, dt, substeps=2)
    plant.offer_wrench(0, TAU[0])
    plant.offer_wrench(1, TAU[1])
    e, s = ETA0, SIGMA0
    for k in range(3):  # the wrench is held over every following step
        plant.step()
        e, s = rk4_step(P, k * dt, e, s, TAU, paper_disturbance, dt, substeps=2)
    np.testing.assert_array_equal(plant.eta, e)
    np.testing.assert_array_equal(plant.sigma, s)
    assert plant.k == 3
    np.testing.assert_array_equal(plant.delivered, [1, 1])


def test_plant_channels_transport_rerotates_u_eq() -> None:
    dt = 0.01
    u_eq = TAU / P.mass_diag
    plant = Plant(P, ETA0, SIGMA0, paper_disturbance, dt, transport="channels")
    for i in range(2):
        for j in range(5):
            plant.offer_channel(i, j, u_eq[i, j])
    plant.step()
    e, s = rk4_step(P, 0.0, ETA0, SIGMA0, u_eq, paper_disturbance, dt, earth_input=True)
    np.testing.assert_allclose(plant.eta, e, rtol=0, atol=1e-15)
    np.testing.assert_allclose(plant.sigma, s, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(plant.delivered, [5, 5])
