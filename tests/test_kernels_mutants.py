"""Tests written against the survivors of the mutation run on the compiled core
(docs/mutation.md): each checks a documented rule through a public function, against a value
derived independently in the test (never by calling the code under test twice)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auv_formation.accumulators import C_STEPS, I_OUT_E1, Accumulators, settling_e1
from auv_formation.controller import BarrierGains, nominal_control
from auv_formation.engine import simulate, simulate_batch, simulate_metrics
from auv_formation.event_controller import (
    HoldState,
    applied_input,
    control_step,
    initial_hold,
    wrench_from_input,
)
from auv_formation.metrics import run_metrics, settling_time
from auv_formation.observers import FDO, FTDO, RSDASO, KernelObserver, ObserverState
from auv_formation.scenario import build_scenario
from auv_formation.sig import log_abs, sgn, sig, sig_from_log, sig_pow
from auv_formation.stepper import ControllerStepper, ObserverStepper
from auv_formation.triggers import TRIGGER_STATE, TriggerParams
from auv_formation.triggers.channel import decide
from plant_sim.counter_rng import STREAM_LINK, STREAM_NOISE, gaussian, uniform
from plant_sim.disturbance import Disturbance
from plant_sim.integrate import rk4_step
from plant_sim.link import WRENCH_SLOT, Link
from plant_sim.model import (
    THETA_LIMIT,
    AUVParams,
    SingularAttitudeError,
    check_attitude,
    derivatives,
)
from plant_sim.plant import Plant, advance_rows
from tests.conftest import paper_config

P = AUVParams()

# ----------------------------------------------------------------------------- counter RNG

M32 = 0xFFFFFFFF


def fmix32(h: int) -> int:
    """murmur3's 32-bit finaliser with Python's unbounded integers (no split products)."""
    h ^= h >> 16
    h = (h * 0x85EBCA6B) & M32
    h ^= h >> 13
    h = (h * 0xC2B2AE35) & M32
    h ^= h >> 16
    return h


def hash6(seed: int, stream: int, step: int, row: int, slot: int, salt: int) -> int:
    """The chain of plant_sim/counter_rng.py's docstring: the finaliser applied in turn to the
    seed (low and high words), the stream and salt, the step (low, high), row and slot."""
    h = fmix32((seed & M32) ^ 0x9E3779B9)
    h = fmix32(h ^ ((seed >> 32) & M32))
    h = fmix32(h ^ ((stream * 0x10001 + salt) & M32))
    h = fmix32(h ^ (step & M32))
    h = fmix32(h ^ ((step >> 32) & M32))
    return fmix32(h ^ ((row * 64 + slot) & M32))


def uniform_by_hand(seed: int, stream: int, step: int, row: int, slot: int) -> float:
    """27 + 26 = 53 random bits over 2^53."""
    a = hash6(seed, stream, step, row, slot, 0) >> 5
    b = hash6(seed, stream, step, row, slot, 1) >> 6
    return (a * 2.0**26 + b) / 2.0**53


COORDS = [(0, STREAM_LINK, 0, 0, 0), (1, STREAM_NOISE, 1, 1, 1), (7, STREAM_LINK, 123, 3, 5),
          (2**40 + 5, STREAM_NOISE, 2**33 + 17, 999, 4), (2**63 - 1, STREAM_LINK, 10**12, 7, 2),
          (12345, STREAM_NOISE, 30000, 1, 9)]


def test_fmix32_known_values() -> None:
    """The finaliser itself against published murmur3 fmix32 outputs: fmix32(0) = 0,
    fmix32(1) = 0x514E28B7."""
    assert fmix32(0) == 0
    assert fmix32(1) == 0x514E28B7


@pytest.mark.parametrize("c", COORDS)
def test_uniform_is_the_documented_hash_of_its_coordinates(c: tuple[int, ...]) -> None:
    assert uniform(*c) == uniform_by_hand(*c)


@pytest.mark.parametrize("c", COORDS)
def test_gaussian_is_box_muller_on_two_uniforms_of_its_slot(c: tuple[int, ...]) -> None:
    seed, stream, step, row, slot = c
    u1 = 1.0 - uniform_by_hand(seed, stream, step, row, 2 * slot)
    u2 = uniform_by_hand(seed, stream, step, row, 2 * slot + 1)
    want = math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
    assert gaussian(*c) == pytest.approx(want, rel=1e-15, abs=1e-15)


def test_every_coordinate_changes_the_draw() -> None:
    base = (11, STREAM_LINK, 40, 2, 3)
    u0 = uniform(*base)
    for i in range(5):
        c = list(base)
        c[i] += 1
        assert uniform(*c) != u0, i


# ----------------------------------------------------------------------------- link


def plant(n: int = 1, link: Link | None = None, transport: str = "wrench",
          noise_std: np.ndarray | None = None, noise_seed: int | np.ndarray = 0,
          row_ids: np.ndarray | None = None) -> Plant:
    return Plant(P, np.zeros((n, 5)), np.zeros((n, 5)), Disturbance(), 0.01, 1, transport,
                 link, row_ids=row_ids, noise_std=noise_std, noise_seed=noise_seed)


def wrench(k: int) -> np.ndarray:
    return np.array([1.0, 2.0, 3.0, 4.0, 5.0]) * (k + 1)


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_a_wrench_sent_at_k_is_held_from_step_k_plus_delay(delay: int) -> None:
    """With no loss, the wrench offered at step k is the held input of the integration from
    t_{k+delay} (and the plant holds the previous one until then)."""
    p = plant(link=Link(0.0, delay, 0))
    held = []
    for k in range(8):
        if k in (1, 4):
            p.offer_wrench(0, wrench(k))
        p.step()
        held.append(p.held[0].copy())
    for k in range(8):
        sent = [s for s in (1, 4) if s + delay <= k]
        want = wrench(sent[-1]) if sent else np.zeros(5)
        np.testing.assert_array_equal(held[k], want, err_msg=f"step {k}")
    assert p.delivered.dtype == np.int64
    assert p.offered == (2 if delay else 0)
    assert p.dropped == 0
    assert int(p.delivered[0]) == 2


def test_channel_messages_wait_delay_steps_each() -> None:
    p = plant(link=Link(0.0, 2, 0), transport="channels")
    p.offer_channel(0, 3, 0.5)
    p.step()  # k = 0 -> 1: not yet due
    np.testing.assert_array_equal(p.held[0], 0.0)
    p.offer_channel(0, 1, -0.25)
    p.step()  # k = 1 -> 2: the step-0 message is due at step 2
    np.testing.assert_array_equal(p.held[0], 0.0)
    p.step()  # k = 2: channel 3 applied
    np.testing.assert_array_equal(p.held[0], [0.0, 0.0, 0.0, 0.5, 0.0])
    p.step()  # k = 3: channel 1 applied, channel 3 kept
    np.testing.assert_array_equal(p.held[0], [0.0, -0.25, 0.0, 0.5, 0.0])
    assert int(p.delivered[0]) == 2 and p.offered == 2


@pytest.mark.parametrize("transport", ["wrench", "channels"])
def test_drops_are_the_uniform_draws_of_their_coordinates(transport: str) -> None:
    """A message sent at step k by row r is dropped iff uniform(seed, STREAM_LINK, k, r,
    slot) < p, slot = WRENCH_SLOT for a wrench or the channel; counters count exactly."""
    prob, seed, rows, steps = 0.4, 21, np.array([3, 8]), 60
    p = plant(2, Link(prob, 1, seed), transport, row_ids=rows)
    offered = dropped = 0
    for k in range(steps):
        for i in range(2):
            if transport == "wrench":
                p.offer_wrench(i, wrench(k))
                slots = [WRENCH_SLOT]
            else:
                j = (k + i) % 5
                p.offer_channel(i, j, 1e-3 * (k + 1))
                slots = [j]
            for s in slots:
                offered += 1
                dropped += uniform(seed, STREAM_LINK, k, int(rows[i]), s) < prob
        before = p.held.copy()
        p.step()
        # what arrives at step k was sent at k - 1 and not dropped
        for i in range(2):
            if k == 0:
                continue
            s = WRENCH_SLOT if transport == "wrench" else (k - 1 + i) % 5
            kept = not uniform(seed, STREAM_LINK, k - 1, int(rows[i]), s) < prob
            if transport == "wrench":
                want = wrench(k - 1) if kept else before[i]
                np.testing.assert_array_equal(p.held[i], want)
            else:
                assert p.held[i, s] == (1e-3 * k if kept else before[i, s])
    assert p.offered == offered and p.dropped == dropped
    assert 0 < dropped < offered
    assert int(p.delivered.sum()) == offered - dropped - sum(
        not uniform(seed, STREAM_LINK, steps - 1, int(rows[i]),
                    WRENCH_SLOT if transport == "wrench" else (steps - 1 + i) % 5) < prob
        for i in range(2))  # the last step's survivors are still in flight


def test_an_ideal_link_applies_at_once_and_counts_a_wrench_as_one_message() -> None:
    p = plant()
    p.offer_wrench(0, wrench(0))
    np.testing.assert_array_equal(p.held[0], wrench(0))
    assert int(p.delivered[0]) == 1 and p.offered == 0
    c = plant(transport="channels")
    c.offer_channel(0, 2, 1.5)
    c.offer_channel(0, 4, -1.0)
    np.testing.assert_array_equal(c.held[0], [0.0, 0.0, 1.5, 0.0, -1.0])
    assert int(c.delivered[0]) == 2


def test_a_delayed_wrench_counts_as_one_delivered_message() -> None:
    p = plant(link=Link(0.0, 1, 0))
    p.offer_wrench(0, wrench(0))
    p.step()
    p.step()
    assert int(p.delivered[0]) == 1


# ----------------------------------------------------------------------------- noise


def test_measured_pose_is_eta_plus_std_times_the_noise_draw() -> None:
    std = np.array([[0.01, 0.0, 0.02, 0.0087, 0.0], [0.0, 0.03, 0.0, 0.0, 0.001]])
    seeds, rows = np.array([5, 9]), np.array([0, 4])
    p = plant(2, noise_std=std, noise_seed=seeds, row_ids=rows)
    p.eta[:] = [[1.0, -2.0, 3.0, 0.1, -0.2], [0.5, 0.25, -1.0, 0.0, 1.0]]
    for k in range(3):
        got = p.measured().copy()
        for i in range(2):
            for j in range(5):
                g = gaussian(int(seeds[i]), STREAM_NOISE, k, int(rows[i]), j)
                want = p.eta[i, j] + std[i, j] * g if std[i, j] > 0 else p.eta[i, j]
                assert got[i, j] == want, (k, i, j)
        p.step()
    assert np.all(p.measured()[std == 0.0] == p.eta[std == 0.0])


# ----------------------------------------------------------------------------- small pieces


def test_sig_is_zero_at_zero_and_odd() -> None:
    """sig^p(0) = 0 (Section 2.1), for the array form and the kernels."""
    assert sig(np.array([0.0]), 0.8)[0] == 0.0
    assert sig_pow(0.0, 0.8) == 0.0
    assert sgn(0.0) == 0.0 and sgn(2.0) == 1.0 and sgn(-3.0) == -1.0
    a = np.array([-2.0, -0.5, 0.3, 4.0])
    np.testing.assert_allclose(sig(a, 0.8), np.abs(a) ** 0.8 * np.sign(a), rtol=1e-15)


@pytest.mark.parametrize("a", [-3.0, -1e-3, 0.0, 2e-4, 0.7, 5.0])
@pytest.mark.parametrize("p", [2 / 3, 0.8, 1.2, 2.0])
def test_sig_from_log_is_the_signed_power(a: float, p: float) -> None:
    want = abs(a) ** p * (1.0 if a > 0 else -1.0 if a < 0 else 0.0)
    assert log_abs(a) == pytest.approx(math.log(abs(a) + 1e-300))
    assert sig_from_log(log_abs(a), sgn(a), p) == pytest.approx(want, rel=1e-13, abs=1e-300)
    assert sig_pow(a, p) == pytest.approx(want, rel=1e-13, abs=1e-300)


def test_phase_shifted_disturbance_by_hand() -> None:
    """with_phases: A sin(wt) + B cos(wt) becomes A sin(wt + p) + B cos(wt + p)."""
    d = Disturbance.paper()
    ph = np.linspace(-1.0, 1.0, d.a_sin.size).reshape(d.a_sin.shape)
    s = d.with_phases(ph)
    for t in (0.0, 3.3, 47.0):
        want = d.const + sum(d.a_sin[f] * np.sin(d.freqs[f] * t + ph[f])
                             + d.a_cos[f] * np.cos(d.freqs[f] * t + ph[f])
                             for f in range(d.freqs.size))
        np.testing.assert_allclose(s(t), want, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(s.const, d.const)
    np.testing.assert_array_equal(s.freqs, d.freqs)


def test_disturbances_are_equal_by_value_and_hash_alike() -> None:
    a, b = Disturbance.paper(), Disturbance.paper()
    assert a == b and hash(a) == hash(b) and a is not b
    assert a != Disturbance() and a != "paper"
    for name in ("freqs", "const", "a_sin", "a_cos"):
        arr = getattr(a, name).copy()
        arr.flat[0] += 1.0
        other = Disturbance(**{k: (arr if k == name else getattr(a, k))
                               for k in ("freqs", "const", "a_sin", "a_cos")})
        assert other != a, name
    assert a.scaled(2.0) != a and a.scaled(1.0) is a
    np.testing.assert_allclose(a.scaled(2.0)(5.0), 2.0 * a(5.0), rtol=1e-15)


# ----------------------------------------------------------------------------- array wrappers


def trigger_params(mode: str, shape: tuple[int, ...] = (5,)) -> TriggerParams:
    return TriggerParams(mode, *(np.full(shape, v) for v in (0.1, 0.05, 0.01, 0.01, 0.1)))


@pytest.mark.parametrize("mode", ["switching", "synchronous", "time"])
def test_decide_on_one_row_of_five_equals_a_one_row_array(mode: str) -> None:
    """A single follower's (5,) vectors decide as the (1, 5) array does, shapes kept."""
    held = np.array([0.0, 0.3, 0.0, 0.05, 0.0])
    u_bar = np.array([1.0, 0.0, -0.2, 0.0, 0.0])
    e2 = np.array([0.2, 0.0, 0.1, 0.0, 0.0])
    one = decide(held, u_bar, e2, trigger_params(mode), first=False)
    two = decide(held[None], u_bar[None], e2[None], trigger_params(mode, (1, 5)), first=False)
    for name in ("held", "fired", "varpi", "relative"):
        a, b = getattr(one, name), getattr(two, name)
        assert a.shape == (5,) and b.shape == (1, 5), name
        np.testing.assert_array_equal(a, b[0], err_msg=name)
    if mode == "synchronous":
        assert one.fired.all()  # channel 0 crosses its threshold: all five are sent


def test_decide_on_a_batch_of_rows_keeps_the_leading_axes() -> None:
    rng = np.random.default_rng(3)
    held, u_bar, e2 = (rng.normal(0, 0.3, (2, 3, 5)) for _ in range(3))
    d = decide(held, u_bar, e2, trigger_params("synchronous", (2, 3, 5)), first=False)
    flat = decide(held.reshape(6, 5), u_bar.reshape(6, 5), e2.reshape(6, 5),
                  trigger_params("synchronous", (6, 5)), first=False)
    assert d.fired.shape == (2, 3, 5)
    np.testing.assert_array_equal(d.fired.reshape(6, 5), flat.fired)
    np.testing.assert_array_equal(d.held.reshape(6, 5), flat.held)


def test_synchronous_decisions_need_rows_of_five() -> None:
    with pytest.raises(ValueError) as err:
        decide(np.zeros(3), np.ones(3), np.ones(3), trigger_params("synchronous", (3,)),
               first=False)
    assert str(err.value) == "synchronous and per-row modes need rows of five channels"
    # independent channels of another length decide one by one
    d = decide(np.zeros(3), np.ones(3), np.full(3, 0.2), trigger_params("switching", (3,)),
               first=False)
    assert d.fired.shape == (3,)
    g = decide(np.zeros((2, 3)), np.ones((2, 3)), np.full((2, 3), 0.2),
               trigger_params("switching", (2, 3)), first=False)
    assert g.fired.shape == g.held.shape == (2, 3)
    np.testing.assert_array_equal(g.varpi[1], d.varpi)


def test_model_functions_keep_the_shape_of_one_vehicle() -> None:
    eta, sigma = np.array([1.0, 2.0, 3.0, 0.2, -0.4]), np.array([0.5, -0.1, 0.2, 0.05, 0.1])
    ed, sd = derivatives(P, eta, sigma, np.ones(5), np.zeros(5))
    assert ed.shape == (5,) and sd.shape == (5,)
    e2, s2 = derivatives(P, eta[None], sigma[None], np.ones((1, 5)), np.zeros((1, 5)))
    np.testing.assert_array_equal(ed, e2[0])
    np.testing.assert_array_equal(sd, s2[0])


def test_violation_flags_are_bool() -> None:
    g = BarrierGains(kappa1=np.full(5, 1.0), kappa2=np.full(5, 1.0), b1=np.ones(5),
                     c1=np.ones(5), b2=np.ones(5), c2=np.ones(5))
    x = np.array([[0.5, 2.0, 0.0, 0.0, 0.0]])
    out = nominal_control(x, np.zeros(5), np.zeros(5), np.zeros(5), np.zeros(5),
                          np.array([[0.0, 0.0, 3.0, 0.0, 0.0]]), np.zeros(5), g)
    assert out.violated1.dtype == np.bool_ and out.violated2.dtype == np.bool_
    np.testing.assert_array_equal(out.violated1, [[False, True, False, False, False]])
    assert out.violated2[0, 2]


# ----------------------------------------------------------------------------- accumulated metrics

ACC_CASES = [
    ("simulation.duration=4.0",),
    ("simulation.duration=0.02",),  # two steps: a one-step tail
    ("simulation.duration=3.0", "transport.mode=channels", "transport.drop_probability=0.3",
     "transport.delay_steps=2", "transport.seed=4", "sensors.pose_noise_std=0.01",
     "metrics.tail_fraction=0.3", "trigger.mode=synchronous"),
]
STOPS = ("simulation.duration=2.0", "followers[1].initial_velocity=[6, 0, 0, 0, 0]")


def assert_same_metrics(a, b) -> None:
    for key, va in a.__dict__.items():
        vb = getattr(b, key)
        if key == "median_inter_event_s":
            assert vb == [None] * 5
        elif isinstance(va, list):
            assert len(va) == len(vb) == 5, key
            for x, y in zip(va, vb, strict=True):
                assert (x is None) == (y is None), key
                if isinstance(x, float):
                    assert y == pytest.approx(x, rel=1e-12, abs=0), key
                else:
                    assert x == y, key
        else:
            assert va == vb, key


@pytest.mark.parametrize("overrides", ACC_CASES, ids=["paper", "two-steps", "lossy"])
def test_accumulated_metrics_equal_the_arrays_metrics_field_by_field(
        overrides: tuple[str, ...]) -> None:
    """simulate_metrics (no per-step arrays) gives every field of run_metrics on the arrays
    (the median interval, which needs every interval, is documented as None), and the e1
    settling time is metrics.settling_time of |e1| in the 1 % band of kappa1."""
    cfg = paper_config(*overrides)
    m = cfg.metrics
    r = simulate(cfg, progress=False)
    full = run_metrics(r, m.observer_band_x, m.observer_band_v, m.tail_fraction)
    bm = simulate_metrics(build_scenario(cfg))
    assert bm.steps_done == [r.steps_done] and bm.stop_reasons == [r.stop_reason]
    assert bm.wall_s > 0.0
    for a, b in zip(full, bm.followers[0], strict=True):
        assert_same_metrics(a, b)
    K = r.steps_done
    for i, got in enumerate(bm.e1_settling_s[0]):
        band = 0.01 * r.kappa1[i]
        want = [settling_time(r.signals["e1"][:K, i, j:j + 1], r.t[:K], band[j])[0]
                for j in range(5)]
        assert got == want, i


@pytest.mark.xfail(strict=True, reason="known divergence: for a run stopped by a barrier "
                   "crossing at step k the accumulators also fold step k (steps k + 1, the "
                   "crossing counted) and their tail starts at the full horizon's tail (tail "
                   "RMS 0.0), while run_metrics scores the k steps before the stop")
def test_accumulated_metrics_of_a_stopped_run_equal_the_arrays_metrics() -> None:
    cfg = paper_config(*STOPS)
    full = run_metrics(simulate(cfg, progress=False))
    for a, b in zip(full, simulate_metrics(build_scenario(cfg)).followers[0], strict=True):
        assert_same_metrics(a, b)


def test_row_ids_and_link_seeds_fix_the_draws_of_a_batch_row() -> None:
    lossy = ("simulation.duration=1.0", "transport.drop_probability=0.3",
             "sensors.pose_noise_std=0.01")
    base = simulate_metrics([paper_config(*lossy)])
    again = simulate_metrics([paper_config(*lossy)], row_ids=np.array([0, 1]),
                             link_seeds=np.array([0, 0]))
    seeded = simulate_metrics([paper_config(*lossy, "transport.seed=9")])
    by_arg = simulate_metrics([paper_config(*lossy)], link_seeds=np.array([9, 9]))
    swapped = simulate_metrics([paper_config(*lossy)], row_ids=np.array([1, 0]))

    def key(b):
        return [(f.channel_updates, f.tail_rms_e1) for f in b.followers[0]]

    assert [f.name for f in base.followers[0]] == ["0/auv1", "0/auv2"]  # batch row names
    assert key(again) == key(base)
    assert key(by_arg) == key(seeded) != key(base)
    assert key(swapped) != key(base)


# ----------------------------------------------------------------------------- control step


@pytest.mark.parametrize("overrides", [(), ("transport.mode=channels",),
                                       ("controller.vd_dot=backward",)],
                         ids=["wrench", "channels", "backward"])
def test_control_step_is_the_law_then_the_trigger_on_the_applied_input(
        overrides: tuple[str, ...]) -> None:
    """control_step's outputs, wired through the public functions: the law (23) by
    nominal_control, the decision by decide on the input the vehicle receives (R M^-1 tau in
    wrench transport, u_eq in channels), the held wrench M R^-1 u_eq, the hold carried on."""
    sc = build_scenario(paper_config("simulation.duration=1.0", *overrides))
    rng = np.random.default_rng(7)
    hold = initial_hold(sc.n)
    backward = sc.config.controller.vd_dot == "backward"
    for k in range(3):
        x = sc.eta0 + rng.normal(0.0, 0.02, (sc.n, 5))
        x0, x0d, x0dd = (rng.normal(0.0, 0.1, 5) for _ in range(3))
        vh, drift = rng.normal(0.0, 0.1, (sc.n, 5)), rng.normal(0.0, 0.1, (sc.n, 5))
        cs = control_step(sc, hold, x, x0, x0d, x0dd, vh, drift)
        law = nominal_control(x, x0, x0d, x0dd, sc.offsets, vh, drift, sc.gains,
                              hold.v_d_prev if backward else None,
                              sc.dt if backward else None)
        for name in ("e1", "e2", "v_d", "v_d_dot", "e_bar", "u_bar", "violated1",
                     "violated2"):
            np.testing.assert_array_equal(getattr(cs.control, name), getattr(law, name),
                                          err_msg=name)
        before = applied_input(sc, hold, x)
        dec = decide(before, law.u_bar, law.e2, sc.trigger, first=k == 0)
        for name in ("held", "fired", "varpi", "relative"):
            np.testing.assert_allclose(getattr(cs.decision, name), getattr(dec, name),
                                       rtol=1e-12, atol=1e-15, err_msg=name)
        np.testing.assert_array_equal(cs.applied, cs.decision.held)
        assert cs.send.dtype == np.bool_ and cs.decision.fired.dtype == np.bool_
        assert cs.decision.relative.dtype == np.bool_
        assert cs.control.violated1.dtype == cs.control.violated2.dtype == np.bool_
        np.testing.assert_array_equal(cs.send, cs.decision.fired.any(axis=1))
        if sc.transport == "wrench":
            sent = cs.send[:, None]
            np.testing.assert_allclose(
                cs.tau, np.where(sent, wrench_from_input(sc, x, cs.applied), hold.tau),
                rtol=1e-12, atol=1e-12)
        else:
            np.testing.assert_allclose(cs.tau, wrench_from_input(sc, x, cs.applied),
                                       rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(cs.state.u_eq, cs.applied)
        np.testing.assert_array_equal(cs.state.v_d_prev, law.v_d)
        assert cs.state.step == k + 1 and cs.state.trigger.shape == (sc.n, TRIGGER_STATE)
        hold = cs.state


def test_applied_input_and_wrench_by_hand() -> None:
    """R(eta) M^-1 tau and M R(eta)^-1 u_eq with R of Eq. (10) written out."""
    sc = build_scenario(paper_config("simulation.duration=1.0"))
    eta = np.array([[1.0, 2.0, 0.5, 0.3, -0.7], [0.0, 0.0, 0.0, -0.2, 2.0]])
    tau = np.array([[10.0, -5.0, 3.0, 1.0, -2.0], [0.0, 4.0, -1.0, 0.5, 0.25]])
    m = sc.params.mass_diag
    want = np.empty((2, 5))
    for i in range(2):
        th, ps = eta[i, 3], eta[i, 4]
        R = np.array([[np.cos(ps) * np.cos(th), -np.sin(ps), np.cos(ps) * np.sin(th), 0, 0],
                      [np.sin(ps) * np.cos(th), np.cos(ps), np.sin(ps) * np.sin(th), 0, 0],
                      [-np.sin(th), 0, np.cos(th), 0, 0],
                      [0, 0, 0, 1, 0], [0, 0, 0, 0, 1 / np.cos(th)]])
        want[i] = R @ (tau[i] / m)
    hold = HoldState(tau=tau, u_eq=np.zeros((2, 5)), v_d_prev=None, step=1)
    np.testing.assert_allclose(applied_input(sc, hold, eta), want, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(wrench_from_input(sc, eta, want), tau, rtol=1e-12, atol=1e-12)
    ch = build_scenario(paper_config("simulation.duration=1.0", "transport.mode=channels"))
    u = np.arange(10.0).reshape(2, 5)
    np.testing.assert_array_equal(applied_input(ch, HoldState(tau, u, None, 1), eta), u)


# ----------------------------------------------------------------------------- plant stepping


def _near_singular_plant(which: int) -> Plant:
    eta0, sigma0 = np.zeros((3, 5)), np.zeros((3, 5))
    eta0[which, 3] = THETA_LIMIT - 1e-3
    sigma0[which, 3] = 1.0  # q = 1 rad/s: theta passes the limit within the step
    return Plant(P, eta0, sigma0, Disturbance(), 0.01)


@pytest.mark.parametrize("which", [0, 2])
def test_advance_rows_returns_the_first_singular_vehicle(which: int) -> None:
    for w, want in ((which, which), (None, -1)):
        p = _near_singular_plant(which) if w is not None else plant(3)
        bad = advance_rows(True, True, 0, 0, 0.0, p.freqs, p.models, p.eta, p.sigma, p.held,
                           p.ring_val, p.ring_mask, p._trig, p.d_const, p.d_sin, p.d_cos,
                           p.dt, p.substeps, p._work, p.delivered)
        assert bad == want


@pytest.mark.parametrize("which", [0, 2])
def test_plant_step_names_the_vehicle_that_became_singular(which: int) -> None:
    p = _near_singular_plant(which)
    with pytest.raises(SingularAttitudeError, match=f"of vehicle {which} is within"):
        p.step()


# ----------------------------------------------------------------------------- rk4_step wrapper


def test_rk4_step_on_one_vehicle_and_on_integer_or_list_inputs() -> None:
    """(5,) vectors give (5,) results equal to the (1, 5) rows; an integer pose, velocity or
    a list wrench is taken as the same float values (documented shapes (N, 5) or (5,))."""
    eta = np.array([1.0, -2.0, 3.0, 0.0, 1.0])
    sigma = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
    tau = [20.0, -10.0, 5.0, 1.0, 2.0]
    d = Disturbance.paper()
    e1, s1 = rk4_step(P, 0.5, eta, sigma, np.array(tau), d, 0.1)
    assert e1.shape == (5,) and s1.shape == (5,)
    e2, s2 = rk4_step(P, 0.5, eta[None], sigma[None], np.array(tau)[None], d, 0.1)
    np.testing.assert_array_equal(e1, e2[0])
    np.testing.assert_array_equal(s1, s2[0])
    e3, s3 = rk4_step(P, 0.5, eta.astype(int), sigma.astype(int), tau, d, 0.1)
    assert e3.dtype == np.float64 and s3.dtype == np.float64
    np.testing.assert_array_equal(e3, e1)
    np.testing.assert_array_equal(s3, s1)


def test_rk4_step_refuses_a_callable_with_its_reason() -> None:
    with pytest.raises(TypeError) as err:
        rk4_step(P, 0.0, np.zeros(5), np.zeros(5), lambda e: e, Disturbance(), 0.1)
    assert str(err.value) == ("rk4_step holds an array: a body wrench, or u_eq with "
                              "earth_input=True")


def test_plant_integrates_each_vehicle_with_its_own_model_and_disturbance() -> None:
    """A list of models (model error) and of disturbances, one per vehicle, against rk4_step
    of each vehicle alone; integer initial states are taken as floats."""
    heavy = AUVParams(m=450.0, X_u=-30.0)
    d0, d1 = Disturbance.paper(), Disturbance.paper().scaled(2.0)
    eta0 = np.array([[0, 0, 1, 0, 0], [2, 1, 0, 0, 1]])  # integers
    sigma0 = np.array([[1, 0, 0, 0, 0], [0, 1, 0, 0, 0]])
    p = Plant([P, heavy], eta0, sigma0, [d0, d1], 0.1)
    tau = np.array([[30.0, 5.0, -4.0, 1.0, 0.5], [10.0, -20.0, 3.0, -1.0, 2.0]])
    for i in range(2):
        p.offer_wrench(i, tau[i])
    p.step()
    p.step()
    for i, (par, dist) in enumerate(((P, d0), (heavy, d1))):
        e, s = eta0[i].astype(float), sigma0[i].astype(float)
        for k in range(2):
            e, s = rk4_step(par, 0.1 * k, e, s, tau[i], dist, 0.1)
        np.testing.assert_allclose(p.eta[i], e, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(p.sigma[i], s, rtol=1e-13, atol=1e-13)
    assert p.params is P


def test_default_noise_seed_is_zero() -> None:
    std = np.full((1, 5), 0.01)
    p = plant(noise_std=std)
    want = [std[0, j] * gaussian(0, STREAM_NOISE, 0, 0, j) for j in range(5)]
    np.testing.assert_array_equal(p.measured()[0], want)


# ----------------------------------------------------------------------------- observer wrappers


@pytest.mark.parametrize("obs", [KernelObserver(g) for g in (RSDASO(), FDO(), FTDO())],
                         ids=lambda o: o.name)
def test_observer_on_one_vehicle_keeps_the_shape_and_equals_the_row_form(obs) -> None:
    """output/advance on (5,) vectors (one vehicle, as a node holds it), integer inputs
    taken as floats, against the (1, 5) form; the state is not modified in place."""
    x0 = np.array([1, 2, 3, 0, 1])  # integers
    s = obs.initial_state(x0)
    x = np.array([1.01, 1.98, 3.02, 0.01, 0.99])
    u = np.array([1, 0, 0, 0, 0])  # integers
    o1 = obs.output(s, x)
    s1 = obs.advance(o1, u, 0.01)
    r = obs.initial_state(x0[None].astype(float))
    o2 = obs.output(r, x[None])
    s2 = obs.advance(o2, u[None].astype(float), 0.01)
    for name in ("x_tilde", "x_hat_dot", "drift", "d_hat_dot"):
        a, b = getattr(o1, name), getattr(o2, name)
        assert a.shape == (5,), name
        np.testing.assert_array_equal(a, b[0], err_msg=name)
    for name in ("x_hat", "v_hat", "d_hat"):
        a, b = getattr(s1, name), getattr(s2, name)
        assert a.shape == (5,) and a.dtype == np.float64, name
        np.testing.assert_array_equal(a, b[0], err_msg=name)
    np.testing.assert_array_equal(s.x_hat, x0)  # unchanged
    np.testing.assert_array_equal(o1.x_tilde, x - x0)


def test_check_attitude_takes_one_pose() -> None:
    check_attitude(np.array([1.0, 2.0, 3.0, 0.3, 2.0]))
    with pytest.raises(SingularAttitudeError, match="not finite"):
        check_attitude(np.array([np.nan, 0.0, 0.0, 0.0, 0.0]))


def test_observer_advance_of_an_integer_state_is_a_float_state() -> None:
    obs = KernelObserver(RSDASO())
    ints = ObserverState(x_hat=np.array([[1, 2, 3, 0, 1]]), v_hat=np.zeros((1, 5), int),
                         d_hat=np.zeros((1, 5), int))
    floats = ObserverState(*(a.astype(float) for a in (ints.x_hat, ints.v_hat, ints.d_hat)))
    x = np.array([[1.3, 2.0, 2.9, 0.0, 1.0]])
    a = obs.advance(obs.output(ints, x), np.ones(5), 0.1)
    b = obs.advance(obs.output(floats, x), np.ones(5), 0.1)
    for name in ("x_hat", "v_hat", "d_hat"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_batch_defaults_keep_e1_e2_and_every_group_reports_its_settling() -> None:
    short = paper_config("simulation.duration=1.0")
    r, slices = simulate_batch([short, short])
    assert set(r.signals) == {"e1", "e2"} and [s.stop - s.start for s in slices] == [2, 2]
    r2, _ = simulate_batch([short], signals=("e1", "e2", "u_eq"))
    assert set(r2.signals) == {"e1", "e2", "u_eq"}
    bm = simulate_metrics([short, short])
    one = simulate_metrics([short])
    assert [len(s) for s in bm.e1_settling_s] == [2, 2]
    assert bm.e1_settling_s[1] == bm.e1_settling_s[0] == one.e1_settling_s[0]


def test_steppers_hold_one_followers_vectors_equal_to_the_array_path() -> None:
    """ObserverStepper / ControllerStepper (what the nodes call): every attribute a (5,)
    vector (flags bool) equal to the array functions on the same follower."""
    sc = build_scenario(paper_config("simulation.duration=1.0")).rows(1)
    ost, cst = ObserverStepper(sc), ControllerStepper(sc)
    obs, hold = sc.observer, initial_hold(1)
    x = sc.eta0[0] + 0.01
    state = obs.initial_state(x[None])
    ref = sc.references()
    for k in range(3):
        ost.output(x)
        out = obs.output(state, x[None])
        for name in ("x_tilde", "x_hat_dot", "drift", "d_hat_dot"):
            assert getattr(ost, name).shape == (5,), name
            np.testing.assert_array_equal(getattr(ost, name), getattr(out, name)[0])
        for name in ("x_hat", "v_hat", "d_hat"):
            assert getattr(ost, name).shape == (5,), name
            np.testing.assert_array_equal(getattr(ost, name), getattr(state, name)[0])
        send = cst.step(k, x, ref.x0[k], ref.x0_dot[k], ref.x0_ddot[k], ost.v_hat, ost.drift)
        cs = control_step(sc, hold, x[None], ref.x0[k], ref.x0_dot[k], ref.x0_ddot[k],
                          out.state.v_hat, out.drift)
        assert send is bool(cs.send[0])
        assert cst.fired.dtype == np.bool_ and cst.violated is False
        for name, want in (("applied", cs.applied), ("tau", cs.tau), ("fired", cs.decision.fired),
                           ("varpi", cs.decision.varpi), ("e1", cs.control.e1),
                           ("e2", cs.control.e2), ("v_d", cs.control.v_d),
                           ("u_bar", cs.control.u_bar)):
            got = getattr(cst, name)
            assert got.shape == (5,), name
            np.testing.assert_array_equal(got, want[0], err_msg=name)
        ost.advance(cst.applied, sc.dt)
        state = obs.advance(out, cs.applied, sc.dt)
        hold = cs.state
        x = x + 0.001


def test_control_step_accepts_a_hold_without_trigger_state() -> None:
    """A HoldState built without its trigger state (the default) decides as initial_hold."""
    sc = build_scenario(paper_config("simulation.duration=1.0"))
    bare = HoldState(tau=np.zeros((2, 5)), u_eq=np.zeros((2, 5)), v_d_prev=None, step=0)
    args = (sc.eta0 + 0.01, np.zeros(5), np.zeros(5), np.zeros(5), np.zeros((2, 5)),
            np.zeros((2, 5)))
    a = control_step(sc, bare, *args)
    b = control_step(sc, initial_hold(2), *args)
    np.testing.assert_array_equal(a.applied, b.applied)
    assert a.state.trigger.shape == (2, TRIGGER_STATE)


@pytest.mark.parametrize("last_out", [-1, 0, 5, 7, 8, 9])
def test_accumulated_settling_equals_settling_time_of_the_arrays(last_out: int) -> None:
    """The last step outside the band (or none, -1) of a 10-step run gives the time
    metrics.settling_time gives on an error array with that pattern."""
    K, dt = 10, 0.1
    err = np.zeros((K, 5))
    if last_out >= 0:
        err[: last_out + 1, 0] = 1.0
        err[last_out, 1] = 1.0
    acc = Accumulators(1)
    acc.counts[0, C_STEPS] = K
    for j in range(5):
        out = np.flatnonzero(err[:, j] >= 0.5)
        acc.ia[0, I_OUT_E1, j] = out[-1] if out.size else -1
    assert settling_e1(acc, 0, dt) == settling_time(err, np.arange(K) * dt, 0.5)


@pytest.mark.parametrize("mode", ["switching", "relative", "fixed", "synchronous"])
def test_decide_first_fires_even_with_nothing_to_correct(mode: str) -> None:
    """t = t_0 fires every channel although varpi equals the held input (|m| = 0); the same
    inputs later fire nothing."""
    z = np.zeros((2, 5))
    p = trigger_params(mode, (2, 5))
    first = decide(z, z, z, p, first=True)
    later = decide(z, z, z, p, first=False)
    assert first.fired.all() and not later.fired.any()
    np.testing.assert_array_equal(first.varpi, z)


# ----------------------------------------------------------------------------- kernels in the loop


def test_rsdaso_with_distinct_mu_and_eps_is_eq_11() -> None:
    """Eq. (11) by hand with every gain different (the paper's mu = eps hides a swap)."""
    o = KernelObserver(RSDASO(a_bar=0.75, b_bar=1.3, mu=(3.0, 5.0, 7.0), eps=(11.0, 13.0, 17.0),
                              gamma=2.0))
    rng = np.random.default_rng(5)
    xh, vh, dh = (rng.normal(0, 0.3, (2, 5)) for _ in range(3))
    x = xh + rng.normal(0, 0.2, (2, 5))
    out = o.output(ObserverState(xh, vh, dh), x)
    e = x - xh

    def s(p: float) -> np.ndarray:
        return np.abs(e) ** p * np.sign(e)

    a = [i * 0.75 - (i - 1) for i in (1, 2, 3)]
    b = [i * 1.3 - (i - 1) for i in (1, 2, 3)]
    np.testing.assert_allclose(out.x_hat_dot, vh + 3 * s(a[0]) + 11 * s(b[0]), rtol=1e-12)
    np.testing.assert_allclose(out.drift, dh + 5 * s(a[1]) + 13 * s(b[1]), rtol=1e-12)
    np.testing.assert_allclose(out.d_hat_dot, 7 * s(a[2]) + 17 * s(b[2]) + 2.0 * np.sign(e),
                               rtol=1e-12)


def test_floored_barrier_slope_by_hand_near_a_tiny_bound() -> None:
    """Below E_FLOOR the slope keeps both terms of [p D + (p - 1) e^2], visible when kappa is
    of the order of the floor."""
    from auv_formation.controller import E_FLOOR, barrier_slope

    kap, e = 1.5e-6, np.array([9e-7, -5e-7])
    D = kap * kap - e * e
    want = 0.0
    for g, p in ((2.0, 1.2), (3.0, 0.8)):
        want = want + g * E_FLOOR ** (p - 1) * D ** (-(p + 1) / 2) * (p * D + (p - 1) * e * e)
    got = barrier_slope(e, np.full(2, kap * kap), (np.full(2, 2.0), np.full(2, 3.0)), (1.2, 0.8))
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_the_result_does_not_depend_on_the_chunk_size(monkeypatch) -> None:
    """The loop runs in chunks of CHUNK steps (progress bar between them): chunks of 7 steps
    give the 2000-step chunk's numbers exactly."""
    import auv_formation.engine as engine

    cfg = paper_config("simulation.duration=0.5", "transport.delay_steps=2",
                       "transport.drop_probability=0.2", "sensors.pose_noise_std=0.01")
    a = simulate(cfg, progress=False)
    monkeypatch.setattr(engine, "CHUNK", 7)
    b = simulate(cfg, progress=False)
    np.testing.assert_array_equal(a.fired, b.fired)
    np.testing.assert_array_equal(a.eta, b.eta)
    np.testing.assert_array_equal(a.delivered, b.delivered)


def test_a_delayed_lossless_link_delays_in_the_engine() -> None:
    """transport.delay_steps with no loss: the engine equals the plant-and-steppers path,
    and differs from the ideal link."""
    from tests.oracles import node_path

    cfg = paper_config("simulation.duration=0.5", "transport.delay_steps=2")
    r = simulate(cfg, progress=False)
    ref = node_path(cfg)
    np.testing.assert_array_equal(r.fired, ref["fired"])
    np.testing.assert_array_equal(r.eta, ref["eta"])
    ideal = simulate(paper_config("simulation.duration=0.5"), progress=False)
    assert not np.array_equal(r.eta, ideal.eta)
    assert r.fired.dtype == np.bool_ and r.relative.dtype == np.bool_ and r.sent.dtype == np.bool_


def _crossings(r) -> list[tuple[int, str, int, int, float, float]]:
    """Every |e| >= kappa in the steps that ran, the stopping step included, from the
    recorded signals (step, follower, channel, error, value, kappa)."""
    last = r.steps_done + (1 if r.stop_reason and "barrier" in r.stop_reason else 0)
    out = []
    for err, name, kap in ((1, "e1", r.kappa1), (2, "e2", r.kappa2)):
        e = r.signals[name][:last]
        for k, q, j in zip(*np.nonzero(~(np.abs(e) < kap)), strict=True):
            out.append((int(k), r.names[q], int(j), err, float(e[k, q, j]), float(kap[q, j])))
    return sorted(out, key=lambda c: (c[0], c[3]))


def test_violations_and_stop_reason_of_a_barrier_crossing() -> None:
    cfg = paper_config(*STOPS)
    r = simulate(cfg, progress=False)
    want = _crossings(r)
    got = [(v.step, v.follower, v.channel, v.error, v.value, v.kappa) for v in r.violations]
    assert got == want and len(want) >= 1
    assert all(v.t == pytest.approx(v.step * cfg.simulation.dt) for v in r.violations)
    k, name, j, err, value, kap = want[0]
    assert r.stop_reason == (f"barrier crossed: follower {name} channel {j + 1} |e{err}| = "
                             f"{abs(value):.4g} >= kappa{err} = {kap:g} at t = "
                             f"{k * cfg.simulation.dt:.2f} s (step {k})")
    # without the e1/e2 arrays only the crossing that stopped the run is known
    bare = simulate(cfg, progress=False, signals=("u_eq",))
    assert [(v.step, v.follower, v.channel, v.error, v.value, v.kappa, v.t)
            for v in bare.violations] == [(k, name, j, err, value, kap,
                                           k * cfg.simulation.dt)]


def test_stop_reason_of_a_later_batch_row_names_its_own_bound() -> None:
    """In a batch, the crossing of group 1's second follower reports that follower's
    kappa2 (1.5 here), not another row's."""
    ok = paper_config("simulation.duration=1.0")
    broken = paper_config("simulation.duration=1.0",
                          "followers[1].initial_velocity=[9, 0, 0, 0, 0]",
                          "followers[1].kappa2=1.5")
    alone = simulate(broken, progress=False)
    assert "kappa2 = 1.5" in alone.stop_reason
    bm = simulate_metrics([ok, broken])
    assert bm.stop_reasons[0] is None
    assert bm.stop_reasons[1] == alone.stop_reason.replace("follower auv2", "follower 1/auv2")


def test_a_saturated_run_counts_every_violation_on_both_paths() -> None:
    cfg = paper_config("simulation.duration=1.0", "controller.on_violation=saturate",
                       "followers[1].initial_velocity=[6, 0, 0, 0, 0]")
    r = simulate(cfg, progress=False)
    assert r.steps_done == cfg.simulation.steps and r.stop_reason is None
    full = run_metrics(r, cfg.metrics.observer_band_x, cfg.metrics.observer_band_v,
                       cfg.metrics.tail_fraction)
    acc = simulate_metrics(build_scenario(cfg)).followers[0]
    assert full[1].constraint_violations == len([v for v in r.violations
                                                 if v.follower == "auv2"]) > 1
    for a, b in zip(full, acc, strict=True):
        assert_same_metrics(a, b)


def test_a_pose_that_becomes_singular_stops_the_engine_with_its_reason() -> None:
    cfg = paper_config("simulation.duration=1.0", "controller.on_violation=saturate",
                       "followers[0].initial_velocity=[0, 0, 0, 40, 0]")
    r = simulate(cfg, progress=False)
    assert r.steps_done < cfg.simulation.steps
    assert r.stop_reason is not None and "where R(eta) is singular" in r.stop_reason
    assert r.stop_reason.startswith(f"step {r.steps_done}: pitch theta")
    bm = simulate_metrics(build_scenario(cfg))
    assert bm.steps_done == [r.steps_done] and bm.stop_reasons == [r.stop_reason]


def test_coriolis_by_hand_for_a_vehicle_with_distinct_added_masses() -> None:
    """Table A1 has m22 = m33 (and I_y = I_z), which hides a swap of the two; another
    vehicle does not."""
    from plant_sim.model import coriolis_times_velocity

    p = AUVParams(m=400.0, X_udot=-40.0, Y_vdot=-250.0, Z_wdot=-330.0)
    m11, m22, m33 = p.mass_diag[:3]
    assert len({m11, m22, m33}) == 3
    u, v, w, q, r = 0.7, -0.3, 0.2, 0.1, -0.4
    want = [m33 * w * q - m22 * v * r, m11 * u * r, -m11 * u * q, (m11 - m33) * u * w,
            (m22 - m11) * u * v]
    np.testing.assert_allclose(coriolis_times_velocity(p, np.array([u, v, w, q, r])), want,
                               rtol=1e-14)


def test_disturbance_coefficients_of_one_are_kept() -> None:
    d = Disturbance(np.array([0.3, 2.0]), np.array([1.0, 0.0, 0.0, 0.0, 1.0]),
                    np.array([[1.0, 0.0, 2.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0, 0.0]]),
                    np.array([[0.0, 1.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0, 3.0]]))
    for t in (0.0, 1.7):
        want = d.const + sum(d.a_sin[f] * np.sin(d.freqs[f] * t) + d.a_cos[f] * np.cos(
            d.freqs[f] * t) for f in range(2))
        np.testing.assert_allclose(d(t), want, rtol=1e-15, atol=1e-15)


def test_channels_due_at_the_same_step_count_one_message_each() -> None:
    """Channels transport: every channel message delivered counts as one, also when several
    fall due at the same step (kills link_deliver mutant 12, ``n = 1`` for ``n += 1``)."""
    p = plant(link=Link(0.0, 1, 0), transport="channels")
    for j, v in ((0, 0.5), (2, -1.0), (4, 2.0)):
        p.offer_channel(0, j, v)
    p.step()  # k = 0: not yet due
    assert int(p.delivered[0]) == 0
    p.step()  # k = 1: the three channels of step 0 arrive together
    np.testing.assert_array_equal(p.held[0], [0.5, 0.0, -1.0, 0.0, 2.0])
    assert int(p.delivered[0]) == 3 and p.offered == 3


@pytest.mark.parametrize("transport", ["wrench", "channels"])
def test_a_draw_equal_to_the_drop_probability_keeps_the_message(transport: str) -> None:
    """A message is dropped iff its draw is strictly below the drop probability (docs: the
    draw is uniform on [0, 1), so P(drop) = p exactly). With p set to the message's own draw
    it is kept (kills link_offer mutants 23 and 52, ``<=`` for ``<``)."""
    seed, slot = 5, WRENCH_SLOT if transport == "wrench" else 2
    u = uniform(seed, STREAM_LINK, 0, 0, slot)
    assert 0.0 < u < 1.0
    p = plant(link=Link(u, 1, seed), transport=transport)
    if transport == "wrench":
        p.offer_wrench(0, wrench(0))
    else:
        p.offer_channel(0, slot, 0.75)
    p.step()
    p.step()
    assert p.offered == 1 and p.dropped == 0
    assert int(p.delivered[0]) == 1


@pytest.mark.parametrize("row_modes", [None, ("switching", "lyapunov")])
def test_decide_sends_a_whole_message_mode_to_message_decide(row_modes) -> None:
    """The per-channel decision refuses the whole-message rules with the one line naming the
    function to use (kills decide mutants 78-82, the message replaced or changed)."""
    mode = "vector" if row_modes is None else "mixed"
    p = TriggerParams(mode, 1.0, 0.5, 0.1, 0.2, 1.0, row_modes=row_modes)
    want = ("whole-message modes decide on the whole wrench: use "
            "auv_formation.triggers.message_decide")
    with pytest.raises(ValueError) as err:
        decide(np.zeros((2, 5)), np.ones((2, 5)), np.ones((2, 5)), p, first=False)
    assert str(err.value) == want


def test_advance_rows_names_the_first_of_two_singular_vehicles() -> None:
    """Vehicles 0 and 2 both pass the attitude limit in the same step: the first is named
    (kills plant.advance_rows mutants 54 and 55, ``bad <= 0`` / ``bad < 1`` for ``bad < 0``,
    which name the last)."""
    eta0, sigma0 = np.zeros((3, 5)), np.zeros((3, 5))
    eta0[[0, 2], 3] = THETA_LIMIT - 1e-3
    sigma0[[0, 2], 3] = 1.0
    p = Plant(P, eta0, sigma0, Disturbance(), 0.01)
    bad = advance_rows(True, True, 0, 0, 0.0, p.freqs, p.models, p.eta, p.sigma, p.held,
                       p.ring_val, p.ring_mask, p._trig, p.d_const, p.d_sin, p.d_cos,
                       p.dt, p.substeps, p._work, p.delivered)
    assert bad == 0


def test_a_plant_built_without_a_noise_seed_draws_with_seed_zero() -> None:
    """Plant's own default ``noise_seed`` is 0 (kills Plant.__init__ mutant 4, default 1;
    the ``plant`` helper above always passes the seed)."""
    std = np.full((1, 5), 0.01)
    p = Plant(P, np.zeros((1, 5)), np.zeros((1, 5)), Disturbance(), 0.01, noise_std=std)
    want = [std[0, j] * gaussian(0, STREAM_NOISE, 0, 0, j) for j in range(5)]
    np.testing.assert_array_equal(p.measured()[0], want)


def test_control_step_reports_each_barrier_violation_under_its_own_name() -> None:
    """A velocity estimate far past the bound of e2 in one channel, the pose on its
    reference: control_step's violated1 and violated2 are the law's, and differ from each
    other (kills control_step mutant 134, ``violated1=bad[:, 1]``)."""
    sc = build_scenario(paper_config("simulation.duration=1.0"))
    hold = initial_hold(sc.n)
    x0, zero = np.zeros(5), np.zeros((sc.n, 5))
    x = x0 - sc.offsets  # every follower on its desired pose x0 - P (18): e1 = 0
    v_hat = zero.copy()
    v_hat[0, 0] = 100.0  # 100 m/s in surge: far past the e2 bound
    law = nominal_control(x, x0, x0, x0, sc.offsets, v_hat, zero, sc.gains)
    assert law.violated2.any() and not law.violated1.any()
    cs = control_step(sc, hold, x, x0, x0, x0, v_hat, zero)
    np.testing.assert_array_equal(cs.control.violated1, law.violated1)
    np.testing.assert_array_equal(cs.control.violated2, law.violated2)


def test_accumulated_metrics_of_a_run_stopped_at_step_0_and_of_a_one_step_run() -> None:
    """A run stopped at step 0 still decided once (its step 0 counts: steps = 1, every channel
    fired), so no reduction; a channel that fired at most once has no inter-event interval
    (None). Kills metrics_from_accumulators 76; its K = 0 branches (50, 57, 60, 67) are
    unreachable from a run, since a run has at least its step 0."""
    stopped = simulate_metrics([paper_config("controller.c2=1e6")])  # diverges at step 0
    assert stopped.steps_done == [0]
    one = simulate_metrics([paper_config("simulation.duration=0.01")])
    assert one.steps_done == [1]
    for bm in (stopped, one):
        for f in bm.followers[0]:
            assert f.steps == 1 and f.channel_updates == [1] * 5
            assert f.reduction_pct == [0.0] * 5
            assert f.min_inter_event_s == [None] * 5


def test_the_delay_model_is_used_from_a_one_step_delay() -> None:
    """With a link that delays every wrench by one step, telling the controller so
    (``controller.link_delay_steps: 1``) lets the observer integrate the input the plant
    really holds: its velocity estimate is better on average (the engine's kernel path; the
    survivor control_step 25 is in the Python wrapper, which the engine does not call)."""
    def obs_v(d: int) -> float:
        bm = simulate_metrics([paper_config("simulation.duration=20", "transport.delay_steps=1",
                                            f"controller.link_delay_steps={d}")])
        return float(np.mean([np.mean(f.observer_tail_rms_v) for f in bm.followers[0]]))

    assert obs_v(1) < 0.95 * obs_v(0)
