"""Barrier-Lyapunov fixed-time backstepping: errors (18), virtual law (19), nominal law (23).

Errors (18)::

    e1 = x - x0 + P              (pose error; desired pose is x0 - P)
    e2 = v_hat - v_d             (velocity error against the virtual control)

The scheme is defined only while ``|e1| < kappa1`` and ``|e2| < kappa2`` (the full-state
constraints). A violated channel is never clipped silently: the violation flags are returned,
the entries used in the laws are replaced by ``(1 - margin) kappa sgn(e)`` so that no NaN can
appear, and the caller decides (stop, or continue saturated: configuration).

The kernel :func:`law_row` evaluates one follower. Its gains are a (6, 5) array (rows
:data:`G_KAPPA1` ... :data:`G_C2`, one column per channel) and its options the vector
:data:`LAW_SIZE` long (``alpha``, ``beta``, ``margin``, the ``v_d_dot`` choice); its outputs a
(6, 5) array (rows :data:`L_E1` ... :data:`L_UBAR`) and (2, 5) violation flags. The barrier
terms themselves are :mod:`auv_formation.barrier`'s, shared with the trigger rules; the gains
and the outputs as arrays (:class:`BarrierGains`, :class:`ControlOutput`) are
:mod:`auv_formation.law_gains`'s, handed on here.
"""

from __future__ import annotations

import numpy as np

from auv_formation.barrier import inside, pair_sum, pair_terms
from auv_formation.law_gains import BarrierGains, ControlOutput
from auv_formation.sig import sgn
from plant_sim.jit import inline_kernel, kernel, swapped

__all__ = [
    "BarrierGains",
    "ControlOutput",
    "barrier_slope",
    "barrier_sum",
    "barrier_term",
    "barrier_term_derivative",
    "coupling_weight",
    "held_pair",
    "held_pair_and_slope",
    "implicit_points",
    "law_row",
    "law_row_explicit",
    "nominal_control",
    "virtual_control",
]

#: Floor on |e| inside |e|^(alpha - 1) of the analytic v_d derivative (docs/equations.md).
E_FLOOR = 1e-6

#: Rows of the per-follower gain array.
G_KAPPA1, G_KAPPA2, G_B1, G_C1, G_B2, G_C2 = range(6)
#: Entries of the option vector: exponents, saturation margin, v_d_dot by backward difference,
#: the hold T (s) of the implicit evaluation (0: the paper's explicit law), the cross term's
#: rate cap w_c (1/s, 0: the paper's cross term), 1 when only the sig^alpha term is held, the
#: per-step gain of the drift's low-pass (``controller.drift_filter``; read by the control
#: row before the law, :func:`~auv_formation.triggers.filter.drift_filter_row`).
O_ALPHA, O_BETA, O_MARGIN, O_BACKWARD, O_HOLD, O_COUPLE, O_HOLD_ALPHA, O_DRIFT = range(8)
LAW_SIZE = 8
#: Newton iterations of :func:`implicit_point` and its stopping tolerance on log|y| (-).
POINT_MAX_ITER = 60
POINT_TOL = 1e-13
#: Rows of the law's output array.
L_E1, L_E2, L_VD, L_VDD, L_EBAR, L_UBAR = range(6)


@kernel
def _pair_slope_floored(e: float, kappa_sq: float, g0: float, p0: float, g1: float,
                        p1: float) -> float:
    """d/de of :func:`~auv_formation.barrier.pair_sum` with ``|e| >= E_FLOOR`` inside
    ``|e|^(p_i-1)``:
    ``sum_i g_i |e|^(p_i-1) (k^2-e^2)^(-(p_i+1)/2) [p_i (k^2-e^2) + (p_i-1) e^2]``."""
    D = kappa_sq - e * e
    e2 = e * e
    le = np.log(max(np.abs(e), E_FLOOR))
    ld = np.log(D)
    total = g0 * np.exp((p0 - 1.0) * le - (0.5 * (p0 + 1.0)) * ld) * (p0 * D + (p0 - 1.0) * e2)
    total = total + g1 * np.exp((p1 - 1.0) * le - (0.5 * (p1 + 1.0)) * ld) * (
        p1 * D + (p1 - 1.0) * e2)
    return total


@inline_kernel
def _pair_sum_and_slope(e: float, kappa_sq: float, g0: float, p0: float, g1: float,
                        p1: float) -> tuple[float, float]:
    """:func:`~auv_formation.barrier.pair_sum` and its slope together: for ``|e| >= E_FLOOR``
    each slope term is the term itself times ``[p_i D + (p_i - 1) e^2] / (|e| D)`` (no further
    log or exp)."""
    t0, t1, D = pair_terms(e, kappa_sq, g0, p0, g1, p1)
    a = np.abs(e)
    if a < E_FLOOR:
        return sgn(e) * (t0 + t1), _pair_slope_floored(e, kappa_sq, g0, p0, g1, p1)
    e2 = e * e
    slope = (t0 * (p0 * D + (p0 - 1.0) * e2) + t1 * (p1 * D + (p1 - 1.0) * e2)) / (a * D)
    return sgn(e) * (t0 + t1), slope


@kernel
def _pair_slope(e: float, kappa_sq: float, g0: float, p0: float, g1: float, p1: float) -> float:
    """d/de of :func:`~auv_formation.barrier.pair_sum` (the same numbers the law uses)."""
    return _pair_sum_and_slope(e, kappa_sq, g0, p0, g1, p1)[1]


@inline_kernel
def implicit_point(e: float, kappa_sq: float, g0: float, p0: float, g1: float, p1: float,
                   hold: float) -> float:
    """Backward-Euler point of a barrier feedback over a hold ``T = hold`` (s)::

        y + T phi(y) = e,    phi(y) = g0 sig^p0(y)/(k^2-y^2)^((p0-1)/2) + g1 sig^p1(y)/(...)

    (``phi`` odd and increasing on (-kappa, kappa): a unique y with the sign of e and
    ``|y| <= |e|``), so the feedback ``phi(y)`` held for T moves the error from e to y instead
    of past zero. Safeguarded Newton in ``z = log|y|`` on the bracket
    ``[min(log|e|, log|e| / p_min) - 60, log|e|]`` (below it the power term alone exceeds
    ``|e|``); each evaluation stops on its own convergence (``|z_n+1 - z_n| < POINT_TOL``)."""
    a = np.abs(e)
    if not a > 0.0:
        return 0.0 * e
    hi = np.log(a)
    lo = min(hi, hi / min(p0, p1)) - 60.0
    z = hi
    for _ in range(POINT_MAX_ITER):
        y = np.exp(z)
        d = kappa_sq - y * y
        ld = np.log(d)
        t0 = g0 * np.exp(p0 * z + 0.5 * (1.0 - p0) * ld)
        t1 = g1 * np.exp(p1 * z + 0.5 * (1.0 - p1) * ld)
        f = y + hold * (t0 + t1) - a
        df = y + hold * (t0 * (p0 * d + (p0 - 1.0) * y * y) / d
                         + t1 * (p1 * d + (p1 - 1.0) * y * y) / d)
        if f > 0.0:
            hi = z
        else:
            lo = z
        zn = z - f / df
        if not (zn >= lo and zn <= hi):
            zn = 0.5 * (lo + hi)
        converged = np.abs(zn - z) < POINT_TOL
        z = zn
        if converged:
            break
    return sgn(e) * np.exp(z)


@inline_kernel
def held_pair(e: float, kappa_sq: float, b: float, beta: float, c: float, alpha: float,
              hold: float, alpha_only: bool) -> float:
    """The barrier terms of (19)/(23) as the law uses them (``controller.hold`` T,
    ``controller.hold_terms``)::

        T = 0:              phi(e) = phi_b(e) + phi_a(e)
        T > 0, both held:   phi(y),               y + T phi(y) = e
        T > 0, alpha held:  phi_a(y) + phi_b(e),  y + T phi_a(y) = e

    (``phi_b = b sig^beta(e)/D^((beta-1)/2)``, ``phi_a = c sig^alpha(e)/D^((alpha-1)/2)``,
    ``D = k^2 - e^2``; :func:`implicit_point`). Holding only the sig^alpha term caps the gain
    near zero (where only that term's slope is unbounded) and keeps the sig^beta term, which
    alone grows without bound at the barrier. ``phi_a`` alone increases only up to
    ``|e| = sqrt(alpha) kappa``, but ``g(y) = y + T phi_a(y)`` still crosses each ``e`` in
    (0, kappa) once on [0, e]: g rises while ``1 + T phi_a' > 0`` and beyond falls to
    ``g(kappa-) = kappa > e``, so the bracketed Newton iteration finds the one root."""
    # one call site per inlined kernel (numba types and lowers each once per call site;
    # docs/performance.md, "Cold start"), the same operations in every case
    split = hold > 0.0 and alpha_only
    g0 = 0.0 if split else b
    y = implicit_point(e, kappa_sq, g0, beta, c, alpha, hold) if hold > 0.0 else e
    v = pair_sum(y, kappa_sq, g0, beta, c, alpha)
    if split:
        return v + pair_sum(e, kappa_sq, b, beta, 0.0, alpha)
    return v


@inline_kernel
def held_pair_and_slope(e: float, kappa_sq: float, b: float, beta: float, c: float,
                        alpha: float, hold: float, alpha_only: bool) -> tuple[float, float]:
    """:func:`held_pair` and its derivative in e: with a held term ``phi(y(e))`` the slope is
    ``phi'(y) / (1 + T phi'(y))`` (bounded by 1/T), the explicit sig^beta term adds its own
    slope (``|e| >= E_FLOOR`` inside ``|e|^(p-1)``, as for the paper's law)."""
    split = hold > 0.0 and alpha_only  # one call site per inlined kernel, as in held_pair
    g0 = 0.0 if split else b
    y = implicit_point(e, kappa_sq, g0, beta, c, alpha, hold) if hold > 0.0 else e
    v, sl = _pair_sum_and_slope(y, kappa_sq, g0, beta, c, alpha)
    if not hold > 0.0:
        return v, sl
    if split:
        vb, sb = _pair_sum_and_slope(e, kappa_sq, b, beta, 0.0, alpha)
        return v + vb, sl / (1.0 + hold * sl) + sb
    return v, sl / (1.0 + hold * sl)


@inline_kernel
def coupling_weight(e1: float, kappa1: float, kappa2: float, wc: float) -> float:
    """Weight of the cross term e_bar of (23) (``controller.coupling_rate`` w_c, 1/s)::

        w(e1) = 1/rho + (1 - 1/rho) |e1| / kappa1,    rho = max(1, (kappa2 / (kappa1 w_c))^2)

    1/rho near zero caps the rate of the e1-e2 cross mode at w_c; the weight returns to the
    paper's 1 at the barrier, so what the cross term leaves uncancelled in the paper's
    Lyapunov derivative, ``(1 - w) e1 e2 / (k1^2 - e1^2) = (1 - 1/rho) e1 e2 / (k1 (k1 + |e1|))``,
    is bounded (docs/choices.md)."""
    r = kappa2 / (kappa1 * wc)
    inv = 1.0 / max(1.0, r * r)
    return inv + (1.0 - inv) * np.abs(e1) / kappa1


@inline_kernel
def law_row(x: np.ndarray, x0: np.ndarray, x0d: np.ndarray, x0dd: np.ndarray,
            offset: np.ndarray, vh: np.ndarray, drift: np.ndarray, gains: np.ndarray,
            opts: np.ndarray, vd_prev: np.ndarray, has_prev: bool, dt: float,
            out: np.ndarray, bad: np.ndarray) -> None:
    """Errors (18), virtual law (19) and nominal law (23) for one follower::

        v_d   = x0_dot - b1 sig^beta(e1)/(k1^2-e1^2)^((beta-1)/2)
                       - c1 sig^alpha(e1)/(k1^2-e1^2)^((alpha-1)/2)                 (19)
        e_bar = e1 (k2^2 - e2^2) / (k1^2 - e1^2)
        u_bar = -drift + v_d_dot - e_bar - b2 sig^beta(e2)/(k2^2-e2^2)^((beta-1)/2)
                                         - c2 sig^alpha(e2)/(k2^2-e2^2)^((alpha-1)/2)  (23)

    where ``drift = v_hat_dot - u_eq`` of the observer (for RSDASO:
    ``mu2 sig^a2(x~) + eps2 sig^b2(x~) + d_hat``). ``v_d_dot`` is analytic
    (``x0_ddot - (d v_d-terms / d e1)(v_hat - x0_dot)``) unless ``opts[O_BACKWARD]``: then
    ``(v_d - v_d_prev) / dt`` (``x0_ddot`` at the first step, ``has_prev`` False).
    ``out`` rows: raw e1, raw e2, v_d, v_d_dot, e_bar, u_bar; ``bad`` rows: |e1| >= kappa1,
    |e2| >= kappa2.

    With a hold ``T = opts[O_HOLD] > 0`` (``controller.hold``, docs/choices.md) the barrier
    terms are evaluated implicitly for an input held T: ``phi1(y1)``, ``phi2(y2)`` with
    ``y + T phi(y) = e`` (:func:`implicit_point`) in place of ``phi1(e1)``, ``phi2(e2)``, and
    the slope in ``v_d_dot`` is ``phi1'(y1) / (1 + T phi1'(y1))`` (= d phi1(y1(e1)) / d e1);
    with ``opts[O_HOLD_ALPHA]`` (``controller.hold_terms: alpha``) only the sig^alpha term is
    held and the sig^beta term stays explicit (:func:`held_pair`). With ``w_c =
    opts[O_COUPLE] > 0`` (``controller.coupling_rate``) the law uses ``w(e1) e_bar``
    (:func:`coupling_weight`) in place of ``e_bar``; ``out`` then holds ``w(e1) e_bar``.
    """
    alpha, beta, margin = opts[O_ALPHA], opts[O_BETA], opts[O_MARGIN]
    backward = opts[O_BACKWARD] != 0.0
    hold = opts[O_HOLD]
    alpha_only = opts[O_HOLD_ALPHA] != 0.0
    wc = opts[O_COUPLE]
    for j in range(5):
        k1, k2 = gains[G_KAPPA1, j], gains[G_KAPPA2, j]
        k1sq, k2sq = k1 * k1, k2 * k2
        e1_raw = x[j] - x0[j] + offset[j]
        e1, bad1 = inside(e1_raw, k1, margin)
        bs1, slope = held_pair_and_slope(e1, k1sq, gains[G_B1, j], beta, gains[G_C1, j],
                                         alpha, hold, alpha_only)
        v_d = x0d[j] - bs1
        e2_raw = vh[j] - v_d
        e2, bad2 = inside(e2_raw, k2, margin)
        if not backward:
            vdd = x0dd[j] - slope * (vh[j] - x0d[j])
        elif has_prev:
            vdd = (v_d - vd_prev[j]) / dt
        else:
            vdd = x0dd[j]
        e_bar = e1 * (k2sq - e2 * e2) / (k1sq - e1 * e1)
        if wc > 0.0:
            e_bar = e_bar * coupling_weight(e1, k1, k2, wc)
        u_bar = vdd - drift[j] - e_bar - held_pair(e2, k2sq, gains[G_B2, j], beta,
                                                   gains[G_C2, j], alpha, hold, alpha_only)
        out[L_E1, j] = e1_raw
        out[L_E2, j] = e2_raw
        out[L_VD, j] = v_d
        out[L_VDD, j] = vdd
        out[L_EBAR, j] = e_bar
        out[L_UBAR, j] = u_bar
        bad[0, j] = bad1
        bad[1, j] = bad2


@inline_kernel
def _no_implicit_point(e: float, kappa_sq: float, g0: float, p0: float, g1: float, p1: float,
                       hold: float) -> float:
    """:func:`implicit_point` where the hold is 0 (``controller.hold``, the paper's law): never
    called (a stand-in in the twins of :func:`plant_sim.jit.swapped`)."""
    return e


#: :func:`law_row` for a law without a hold (``opts[O_HOLD] = 0``, the paper's Eqs. (19),
#: (23)): the same operations on that path; it compiles no :func:`implicit_point` (two Newton
#: iterations inlined; docs/performance.md, "Cold start, part 5").
law_row_explicit = swapped(
    law_row, "law_row_explicit",
    held_pair=swapped(held_pair, "held_pair_explicit", implicit_point=_no_implicit_point),
    held_pair_and_slope=swapped(held_pair_and_slope, "held_pair_and_slope_explicit",
                                implicit_point=_no_implicit_point))


# ----------------------------------------------------------------------------- arrays


@kernel
def _pair_rows(e: np.ndarray, kappa_sq: np.ndarray, g0: np.ndarray, p0: float,
               g1: np.ndarray, p1: float, slope: bool, out: np.ndarray) -> None:
    for i in range(e.shape[0]):
        if slope:
            out[i] = _pair_slope(e[i], kappa_sq[i], g0[i], p0, g1[i], p1)
        else:
            out[i] = pair_sum(e[i], kappa_sq[i], g0[i], p0, g1[i], p1)


def _pair(e: np.ndarray, kappa_sq: np.ndarray, gains: tuple[np.ndarray, ...],
          ps: tuple[float, ...], slope: bool) -> np.ndarray:
    if len(ps) == 1:
        gains, ps = (gains[0], np.zeros(1)), (ps[0], ps[0])
    b = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (e, kappa_sq, *gains)))
    flat = [np.array(a, order="C").ravel() for a in b]
    out = np.empty(flat[0].shape)
    _pair_rows(flat[0], flat[1], flat[2], float(ps[0]), flat[3], float(ps[1]), slope, out)
    return out.reshape(b[0].shape)


def barrier_sum(e: np.ndarray, kappa_sq: np.ndarray, gains: tuple[np.ndarray, ...],
                ps: tuple[float, ...]) -> np.ndarray:
    """``sum_i gain_i sig^{p_i}(e) / (kappa^2 - e^2)^((p_i - 1)/2)`` (one or two terms): the
    barrier terms of (19) and (23)."""
    return _pair(e, kappa_sq, gains, ps, slope=False)


def barrier_slope(e: np.ndarray, kappa_sq: np.ndarray, gains: tuple[np.ndarray, ...],
                  ps: tuple[float, ...]) -> np.ndarray:
    """d/de of :func:`barrier_sum`, with ``|e| >= E_FLOOR`` inside ``|e|^(p_i-1)``."""
    return _pair(e, kappa_sq, gains, ps, slope=True)


@kernel
def _point_rows(e: np.ndarray, kappa_sq: np.ndarray, g0: np.ndarray, p0: float,
                g1: np.ndarray, p1: float, hold: float, out: np.ndarray) -> None:
    for i in range(e.shape[0]):
        out[i] = implicit_point(e[i], kappa_sq[i], g0[i], p0, g1[i], p1, hold)


def implicit_points(e: np.ndarray, kappa_sq: np.ndarray, gains: tuple[np.ndarray, np.ndarray],
                    ps: tuple[float, float], hold: float) -> np.ndarray:
    """:func:`implicit_point` element-wise: ``y + hold phi(y) = e`` with ``phi`` the two-term
    :func:`barrier_sum` of ``gains``, ``ps`` (``hold`` in s)."""
    b = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (e, kappa_sq, *gains)))
    flat = [np.array(a, order="C").ravel() for a in b]
    out = np.empty(flat[0].shape)
    _point_rows(flat[0], flat[1], flat[2], float(ps[0]), flat[3], float(ps[1]), float(hold),
                out)
    return out.reshape(b[0].shape)


def barrier_term(e: np.ndarray, kappa: np.ndarray, gain: np.ndarray, p: float) -> np.ndarray:
    """``gain sig^p(e) / (kappa^2 - e^2)^((p - 1)/2)`` (the shape shared by (19) and (23))."""
    return barrier_sum(e, np.asarray(kappa) * np.asarray(kappa), (gain,), (p,))


def barrier_term_derivative(
    e: np.ndarray, kappa: np.ndarray, gain: np.ndarray, p: float
) -> np.ndarray:
    """d/de of :func:`barrier_term`:
    ``gain |e|^(p-1) (k^2 - e^2)^(-(p+1)/2) [p (k^2 - e^2) + (p - 1) e^2]``, |e| floored."""
    return barrier_slope(e, np.asarray(kappa) * np.asarray(kappa), (gain,), (p,))


def virtual_control(
    e1: np.ndarray, x0_dot: np.ndarray, g: BarrierGains
) -> np.ndarray:
    """Virtual velocity law (19)::

    v_d = x0_dot - b1 sig^beta(e1) / (k1^2 - e1^2)^((beta-1)/2)
                 - c1 sig^alpha(e1) / (k1^2 - e1^2)^((alpha-1)/2)
    """
    return x0_dot - barrier_sum(e1, g.kappa1_sq, (g.b1, g.c1), (g.beta, g.alpha))


@kernel
def _law_rows(x: np.ndarray, x0: np.ndarray, x0d: np.ndarray, x0dd: np.ndarray,
              offset: np.ndarray, vh: np.ndarray, drift: np.ndarray, gains: np.ndarray,
              opts: np.ndarray, vd_prev: np.ndarray, has_prev: bool, dt: float,
              out: np.ndarray, bad: np.ndarray) -> None:
    for i in range(x.shape[0]):
        law_row(x[i], x0[i], x0d[i], x0dd[i], offset[i], vh[i], drift[i], gains[i], opts,
                vd_prev[i], has_prev, dt, out[i], bad[i])


def nominal_control(
    x: np.ndarray,
    x0: np.ndarray,
    x0_dot: np.ndarray,
    x0_ddot: np.ndarray,
    offset: np.ndarray,
    v_hat: np.ndarray,
    drift: np.ndarray,
    g: BarrierGains,
    v_d_prev: np.ndarray | None = None,
    dt: float | None = None,
) -> ControlOutput:
    """Errors (18), virtual law (19) and the nominal law (23) for every follower (kernel
    :func:`law_row`). ``v_d_dot`` is analytic unless ``dt`` is given: then the backward
    difference ``(v_d - v_d_prev) / dt`` (``x0_ddot`` at the first step, ``v_d_prev`` None)."""
    x = np.asarray(x, dtype=float)
    n = x.reshape(-1, 5).shape[0]

    def rows(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=float), (n, 5)))

    prev = rows(np.zeros(5) if v_d_prev is None else v_d_prev)
    gains = np.ascontiguousarray(np.broadcast_to(g.stacked, (n, 6, 5)))
    out = np.empty((n, 6, 5))
    bad = np.zeros((n, 2, 5), dtype=np.bool_)
    _law_rows(rows(x), rows(x0), rows(x0_dot), rows(x0_ddot), rows(offset), rows(v_hat),
              rows(drift), gains, g.options(backward=dt is not None), prev,
              v_d_prev is not None, 0.0 if dt is None else float(dt), out, bad)
    return ControlOutput(
        e1=out[:, L_E1], e2=out[:, L_E2], v_d=out[:, L_VD], v_d_dot=out[:, L_VDD],
        e_bar=out[:, L_EBAR], u_bar=out[:, L_UBAR], violated1=bad[:, 0], violated2=bad[:, 1],
    )
