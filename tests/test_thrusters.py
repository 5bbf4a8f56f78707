"""Thruster layout and allocation (plant_sim/thrusters.py): limits never exceeded, exact
when feasible, the documented priority when not, optimal against scipy's bounded least
squares."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from plant_sim.thrusters import (
    A_HI,
    A_INFO,
    A_LO,
    A_W,
    BUILTIN_LAYOUTS,
    DEFAULT_LIMIT_N,
    P_APPLIED,
    P_COUNT,
    P_PEAK,
    Layout,
    allocate,
    builtin_layout,
    dof_max,
    inscribed_box,
    pack,
    plant_state,
    thruster_wrench,
    thrusters_step,
)

LAYOUTS = {n: builtin_layout(n) for n in BUILTIN_LAYOUTS}
PACKED = {n: pack(lay) for n, lay in LAYOUTS.items()}


def _alloc(name: str, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    act = PACKED[name]
    f = np.zeros(act.shape[1])
    code = allocate(act, np.asarray(tau, dtype=float), f)
    out = np.zeros(5)
    thruster_wrench(act, f, out)
    return f[:LAYOUTS[name].n], out, code


def test_default_layout_couples_dof_and_actuates_all_five() -> None:
    B = LAYOUTS["hover6"].matrix()
    assert B.shape == (5, 6)
    assert LAYOUTS["hover6"].rank() == 5
    # every thruster acts on two DOF (no thruster per DOF): stern surge+yaw, vertical
    # heave+pitch, lateral sway+yaw
    assert all(np.count_nonzero(np.abs(B[:, i]) > 1e-12) == 2 for i in range(6))
    assert LAYOUTS["hover6_stern_failed"].rank() == 5
    F = DEFAULT_LIMIT_N  # pairs: 2F; pitch 2F 0.8 m; yaw 2F 0.35 m + 2F 0.7 m
    np.testing.assert_allclose(dof_max(LAYOUTS["hover6"]),
                               [2 * F, 2 * F, 2 * F, 1.6 * F, 2.1 * F], rtol=1e-6)
    # the failed stern thruster halves surge
    assert dof_max(LAYOUTS["hover6_stern_failed"])[0] == pytest.approx(F, rel=1e-6)


@settings(max_examples=300, deadline=None)
@given(name=st.sampled_from(BUILTIN_LAYOUTS),
       tau=st.lists(st.floats(-1e5, 1e5, allow_nan=False), min_size=5, max_size=5))
def test_limits_never_exceeded(name: str, tau: list[float]) -> None:
    f, _, _ = _alloc(name, np.array(tau))
    lim = LAYOUTS[name].limit
    assert np.all(np.abs(f) <= lim)
    assert np.all(np.isfinite(f))


@settings(max_examples=200, deadline=None)
@given(name=st.sampled_from(BUILTIN_LAYOUTS),
       s=st.lists(st.floats(-1.0, 1.0), min_size=5, max_size=5))
def test_exact_inside_the_inscribed_box(name: str, s: list[float]) -> None:
    tau = np.array(s) * inscribed_box(LAYOUTS[name])
    _f, out, code = _alloc(name, tau)
    assert code == 0  # the minimum-norm exact solution, no iteration
    np.testing.assert_allclose(out, tau, atol=1e-9 * (1 + np.abs(tau).max()))


@settings(max_examples=200, deadline=None)
@given(name=st.sampled_from(BUILTIN_LAYOUTS),
       s=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
# a thruster 1e-5 inside its limit beside one at it: the regularised pass held the first at
# its limit too (eps's bias in surge), and the polish of that face alone missed by 3e-5
@example(name="hover6_stern_failed", s=[1.0, 0.0, 0.0, 0.0, 0.99999, 0.0])
def test_exact_whenever_feasible(name: str, s: list[float]) -> None:
    """Any wrench the thrusters can give (B f for f inside the limits, also outside the
    inscribed box, where B+ tau leaves the limits) is given, up to the regularisation."""
    lay = LAYOUTS[name]
    tau = lay.matrix() @ (np.array(s) * lay.limit)
    f, out, _ = _alloc(name, tau)
    assert np.all(np.abs(f) <= lay.limit)
    np.testing.assert_allclose(out, tau, atol=1e-6 * (1 + np.abs(tau).max()))


def test_priority_when_infeasible() -> None:
    """Surge far beyond the stern pair with a feasible heave and pitch: heave and pitch are
    kept, surge is shrunk to what is left."""
    F = DEFAULT_LIMIT_N
    tau = np.array([10 * F, 0.0, F, F / 4, 0.0])
    _f, out, code = _alloc("hover6", tau)
    assert code > 0
    assert out[2] == pytest.approx(F, rel=1e-4)
    assert out[3] == pytest.approx(F / 4, rel=1e-4)
    assert out[0] == pytest.approx(2 * F, rel=1e-3)  # the stern pair at its limits
    assert abs(out[4]) < 1e-3 * F
    # heave beyond the vertical pair with a sway demand: heave saturates, sway is kept
    _f, out, _ = _alloc("hover6", np.array([0.0, F / 2, 6 * F, 0.0, 0.0]))
    assert out[1] == pytest.approx(F / 2, rel=1e-4)
    assert out[2] == pytest.approx(2 * F, rel=1e-3)
    # an order between DOF: yaw is kept before sway when both cannot be met
    _f, out, _ = _alloc("hover6", np.array([0.0, 1.9 * F, 0.0, 0.0, 2.0 * F]))
    assert out[4] == pytest.approx(2.0 * F, rel=2e-2)
    assert out[1] < 1.9 * F - F / 4


def test_optimal_against_scipy_bounded_least_squares() -> None:
    lsq_linear = pytest.importorskip("scipy.optimize").lsq_linear
    rng = np.random.default_rng(7)
    for name, lay in LAYOUTS.items():
        act = PACKED[name]
        B, W, n = lay.matrix(), act[A_W, :5], lay.n
        eps = act[A_INFO, 2]
        A = np.vstack([W[:, None] * B, np.sqrt(eps) * np.eye(n)])
        lo, hi = act[A_LO, :n], act[A_HI, :n]
        for _ in range(300):
            tau = rng.normal(size=5) * dof_max(lay) * rng.uniform(0.2, 4.0)
            b = np.concatenate([W * tau, np.zeros(n)])
            ref = lsq_linear(A, b, bounds=(lo, np.where(hi > lo, hi, lo + 1e-12)),
                             method="bvls", tol=1e-14)
            f, _, _ = _alloc(name, tau)
            # the weighted wrench error, which the priority is about (scipy solves the
            # regularised programme; ours then removes the regularisation's bias)
            ours = np.sum((W * (B @ f - tau)) ** 2)
            theirs = np.sum((W * (B @ ref.x - tau)) ** 2)
            assert ours <= theirs * (1 + 1e-6) + 1e-12


def test_plant_applies_at_most_the_limits_and_counts_saturation() -> None:
    act = PACKED["hover6"]
    stt = plant_state(act)
    F = DEFAULT_LIMIT_N
    thrusters_step(act, stt, np.array([20 * F, 0.0, 0.0, 0.0, 0.0]), 0.01)
    assert stt[P_APPLIED, 0] == pytest.approx(2 * F)
    assert stt[P_COUNT, 1] == 1  # a saturated step
    thrusters_step(act, stt, np.array([10.0, 0.0, 0.0, 0.0, 0.0]), 0.01)
    assert stt[P_APPLIED, 0] == pytest.approx(10.0)
    assert stt[P_COUNT, 0] == 2 and stt[P_COUNT, 1] == 1
    np.testing.assert_allclose(stt[P_PEAK, :6], [F, F, 0, 0, 0, 0], atol=1e-9)


def test_first_order_lag_mean_thrust() -> None:
    lay = LAYOUTS["hover6"]
    lagged = Layout(lay.name, lay.names, lay.position, lay.direction, lay.limit,
                    np.full(6, 0.5))
    act = pack(lagged)
    stt = plant_state(act)
    dt, tau = 0.01, np.array([100.0, 0.0, 0.0, 0.0, 0.0])
    surge = []
    for _ in range(200):
        thrusters_step(act, stt, tau, dt)
        surge.append(stt[P_APPLIED, 0])
    t = np.arange(1, 201) * dt
    # exact mean of 100 (1 - exp(-t/T)) over each step
    T = 0.5
    exact = 100.0 * (1.0 - (T / dt) * (np.exp(-(t - dt) / T) - np.exp(-t / T)))
    np.testing.assert_allclose(surge, exact, rtol=1e-10)
    assert np.all(np.diff(surge) > 0)


def _stern4() -> Layout:
    """hover6 with a second, weaker stern pair (100 N, 0.2 m off the centre line): eight
    thrusters, four of them for surge."""
    h = LAYOUTS["hover6"]
    return Layout("stern4", (*h.names, "stern_mid_port", "stern_mid_starboard"),
                  np.vstack([h.position, [[-1.0, -0.2, 0.0], [-1.0, 0.2, 0.0]]]),
                  np.vstack([h.direction, [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]]),
                  np.array([DEFAULT_LIMIT_N] * 6 + [100.0, 100.0]), np.zeros(8))


def _least_norm_exact(B: np.ndarray, tau: np.ndarray, lim: np.ndarray) -> np.ndarray:
    """min |f| subject to B f = tau, |f| <= lim, independently of the kernels: f = f_p + N z
    (f_p = B+ tau, N an orthonormal basis of B's null space, so |f|^2 = |f_p|^2 + |z|^2),
    the point of the polytope {z: |f_p + N z| <= lim} nearest the origin, found by trying
    every face of at most dim(z) bounds (the nearest point is the nearest point of the affine
    hull of such a face)."""
    fp = np.linalg.pinv(B) @ tau
    _, sv, vt = np.linalg.svd(B)
    N = vt[int(np.sum(sv > 1e-12)):].T
    k = N.shape[1]
    A, b = np.vstack([N, -N]), np.concatenate([lim - fp, lim + fp])
    best = None
    for size in range(k + 1):
        for S in map(list, itertools.combinations(range(len(b)), size)):
            z = np.linalg.lstsq(A[S], b[S], rcond=None)[0] if S else np.zeros(k)
            if S and np.abs(A[S] @ z - b[S]).max() > 1e-9 * lim.max():
                continue  # the bounds of S do not meet
            if np.all(A @ z <= b + 1e-9 * lim.max()) and (best is None or z @ z < best @ best):
                best = z
    assert best is not None, "the demand is feasible"
    return fp + N @ best


def test_more_than_five_free_thrusters_give_the_least_norm_exact_answer() -> None:
    """With eight thrusters a feasible demand whose B+ tau leaves the limits ends the active
    set with six or seven thrusters strictly inside their limits (free), the polish's branch
    for more than five (``_face_optimum``): it gives the demand exactly (the regularisation
    alone leaves up to 3e-4 of it) and the commands are the least-norm exact ones within the
    limits, checked against an independent solution. By hand: 600 N of surge puts B+ tau at
    150 N on each stern thruster, over the inner pair's 100; the least-norm answer holds the
    inner pair at 100 N and gives 200 N to each outer one (kills the sampled mutant
    ``_polish`` 104 of docs/mutation.md, sample 4, now in ``_face_optimum``:
    ``G = B_F B_F^T`` with ``/`` for ``*``, whose non-finite candidate is refused and leaves
    the regularised answer)."""
    lay = _stern4()
    act, B, lim = pack(lay), lay.matrix(), lay.limit
    f = np.zeros(act.shape[1])
    tau = np.array([600.0, 0.0, 0.0, 0.0, 0.0])
    assert np.abs(np.linalg.pinv(B) @ tau - 150.0 * (B[0] != 0)).max() < 1e-9
    assert allocate(act, tau, f) > 0
    np.testing.assert_allclose(f[:8], [200.0, 200.0, 0, 0, 0, 0, 100.0, 100.0], rtol=0,
                               atol=1e-9)
    rng = np.random.default_rng(1)
    reached = 0
    for _ in range(120):
        tau = B @ (rng.uniform(-1.0, 1.0, 8) * lim)  # feasible by construction
        f[:] = 0.0
        code = allocate(act, tau, f)
        if code == 0 or np.sum(np.abs(f[:8]) < lim * (1 - 1e-9)) <= 5:
            continue  # B+ tau inside the limits, or five free thrusters at most
        reached += 1
        assert np.all(np.abs(f[:8]) <= lim)
        np.testing.assert_allclose(B @ f[:8], tau, rtol=0, atol=1e-10 * np.abs(tau).max())
        np.testing.assert_allclose(f[:8], _least_norm_exact(B, tau, lim), rtol=0, atol=1e-9)
    assert reached >= 15, reached  # 30 of these 120 demands
