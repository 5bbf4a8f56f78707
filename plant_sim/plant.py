"""The plant simulator's state and step: every vehicle, with the inputs it holds.

Shared by the in-process engine (its loop calls :func:`offer_row` and :func:`advance_row`
for each vehicle) and the ROS plant node (through :class:`Plant`). The plant holds either the
body wrench (``wrench`` transport) or the earth-frame input ``u_eq`` (``channels`` transport:
the wrench is re-rotated with attitude at each RK4 stage), zero-order hold between messages.
Messages reach the held input through the link (:mod:`plant_sim.link`): at once on an ideal
link, otherwise dropped or delayed.
"""

from __future__ import annotations

import numpy as np

from plant_sim.disturbance import Disturbance
from plant_sim.integrate import RK4_WORK, rk4_row, rk4_row_body, stage_trig
from plant_sim.jit import kernel, swapped
from plant_sim.link import Link, link_deliver, link_offer
from plant_sim.model import AUVParams, check_attitude, singular
from plant_sim.noise import measure
from plant_sim.thrusters import P_APPLIED, no_thrusters_step, plant_state, thrusters_step

__all__ = ["Plant", "advance_row", "advance_row_wrench", "advance_rows", "advance_rows_thrusters",
           "advance_rows_wrench", "offer_row", "plain_plant"]


@kernel
def offer_row(ideal: bool, wrench: bool, drop_p: float, delay: int, seed: int, row_id: int,
              k: int, values: np.ndarray, mask: np.ndarray, held: np.ndarray,
              ring_val: np.ndarray, ring_mask: np.ndarray, counters: np.ndarray) -> int:
    """A message sent at step k: the whole wrench (``wrench``) or the channels where ``mask``
    is True. On an ideal link it is applied to ``held`` at once (returns the messages
    applied); otherwise it goes through the link and returns 0."""
    if ideal:
        n = 0
        for j in range(5):
            if wrench or mask[j]:
                held[j] = values[j]
                n += 1
        if wrench:
            return 1
        return n
    link_offer(drop_p, delay, seed, row_id, k, values, mask, wrench, ring_val, ring_mask,
               counters)
    return 0


@kernel
def advance_row(ideal: bool, wrench: bool, delay: int, k: int, mv: np.ndarray,
                eta: np.ndarray, sigma: np.ndarray, held: np.ndarray, ring_val: np.ndarray,
                ring_mask: np.ndarray, trig: np.ndarray, const: np.ndarray, a_sin: np.ndarray,
                a_cos: np.ndarray, dt: float, substeps: int, w: np.ndarray, act: np.ndarray,
                pst: np.ndarray, thr: bool) -> tuple[int, bool]:
    """From t_k to t_{k+1}: apply the messages due at k, then RK4 with the held input.
    Returns (messages applied, whether the new pose is singular or not finite).

    With thrusters (``thr``, wrench transport only) the held wrench is what was commanded;
    the vehicle gets what the thrusters give for it
    (:func:`~plant_sim.thrusters.thrusters_step` on the packed layout ``act`` and the
    thruster state ``pst``: allocated within the limits, lagged), ``pst[P_APPLIED]``, held
    over the step. Without, ``act`` and ``pst`` are not read (any 2-D arrays, e.g. (0, 5)).
    One kernel for both, with one call of the inlined RK4: numba types and lowers an inlined
    kernel once per call site (docs/performance.md, "Cold start")."""
    n = 0
    if not ideal:
        n = link_deliver(delay, k, wrench, ring_val, ring_mask, held)
    u = held
    if thr:
        thrusters_step(act, pst, held, dt)
        u = pst[P_APPLIED]
    rk4_row(mv, eta, sigma, u, not (wrench or thr), trig, const, a_sin, a_cos, dt, substeps,
            w)
    return n, singular(eta)


@kernel
def advance_rows_thrusters(ideal: bool, delay: int, k: int, t: float, freqs: np.ndarray,
                           models: np.ndarray, eta: np.ndarray, sigma: np.ndarray,
                           held: np.ndarray, ring_val: np.ndarray, ring_mask: np.ndarray,
                           trig: np.ndarray, const: np.ndarray, a_sin: np.ndarray,
                           a_cos: np.ndarray, dt: float, substeps: int, w: np.ndarray,
                           delivered: np.ndarray, act: np.ndarray, pst: np.ndarray) -> int:
    """:func:`advance_rows` with thrusters (:func:`advance_row` with ``thr``)."""
    stage_trig(freqs, t, dt, substeps, trig)
    bad = -1
    thr = pst.shape[1] > 0  # True, as a bool: a literal True would compile another version
    for i in range(eta.shape[0]):
        n, sing = advance_row(ideal, thr, delay, k, models[i], eta[i], sigma[i], held[i],
                              ring_val[i], ring_mask[i], trig, const[i], a_sin[i], a_cos[i],
                              dt, substeps, w, act[i], pst[i], thr)
        delivered[i] += n
        if sing and bad < 0:
            bad = i
    return bad


@kernel
def advance_rows(ideal: bool, wrench: bool, delay: int, k: int, t: float, freqs: np.ndarray,
                 models: np.ndarray, eta: np.ndarray, sigma: np.ndarray, held: np.ndarray,
                 ring_val: np.ndarray, ring_mask: np.ndarray, trig: np.ndarray,
                 const: np.ndarray, a_sin: np.ndarray, a_cos: np.ndarray, dt: float,
                 substeps: int, w: np.ndarray, delivered: np.ndarray) -> int:
    """:func:`advance_row` for every vehicle (one call per step for the plant node); returns
    the first vehicle whose new pose is singular, or -1."""
    stage_trig(freqs, t, dt, substeps, trig)
    bad = -1
    none = np.empty((0, 5))  # no thrusters
    thr = none.shape[0] > 0  # False, as a bool: a literal False would compile another version
    for i in range(eta.shape[0]):
        n, sing = advance_row(ideal, wrench, delay, k, models[i], eta[i], sigma[i], held[i],
                              ring_val[i], ring_mask[i], trig, const[i], a_sin[i], a_cos[i],
                              dt, substeps, w, none, none, thr)
        delivered[i] += n
        if sing and bad < 0:
            bad = i
    return bad


#: :func:`advance_row` for the ``wrench`` transport without thrusters (``wrench`` True, ``thr``
#: False: the paper's): the same operations on that path; it compiles neither the thrusters
#: (:func:`~plant_sim.thrusters.thrusters_step` and the allocation, ~6 CPU-s) nor the RK4 of
#: an earth-frame input (half of ``advance_row``'s): docs/performance.md, "Cold start, part 4".
advance_row_wrench = swapped(advance_row, "advance_row_wrench",
                             thrusters_step=no_thrusters_step, rk4_row=rk4_row_body)
#: :func:`advance_rows` with :func:`advance_row_wrench` (``wrench`` True only).
advance_rows_wrench = swapped(advance_rows, "advance_rows_wrench",
                              advance_row=advance_row_wrench)


def plain_plant(wrench: bool, thrusters: bool) -> bool:
    """Whether a run with the ``wrench`` transport (``wrench``) and thrusters (``thrusters``)
    runs the twins without thrusters (:func:`advance_row_wrench` and the callers' twins of
    it): the ``wrench`` transport and no thrusters. The one plant-level half of the choice of
    kernels; :func:`auv_formation.event_controller.kernel_kind` (the loop, the controller's
    stepper, the compile stages) adds the trigger's to it, and :class:`Plant` calls this."""
    return wrench and not thrusters


@kernel
def measure_rows(eta: np.ndarray, std: np.ndarray, seeds: np.ndarray, row_ids: np.ndarray,
                 k: int, out: np.ndarray) -> None:
    """Every vehicle's measured pose at step k (:func:`plant_sim.noise.measure`)."""
    for i in range(eta.shape[0]):
        measure(eta[i], std[i], seeds[i], row_ids[i], k, out[i])


class Plant:
    """N vehicles' pose ``eta`` and body velocity ``sigma`` (each ``(N, 5)``) at step ``k``.

    ``params`` is one model for every vehicle or a list of one per vehicle (model error);
    ``disturbance`` likewise. ``row_ids`` are the vehicles' indices in their scenario (they fix
    the link's and the noise's random draws); ``noise_std`` (N, 5) and ``noise_seed`` the pose
    noise (m, rad) that :meth:`measured` adds.
    """

    def __init__(
        self,
        params: AUVParams | list[AUVParams],
        eta0: np.ndarray,
        sigma0: np.ndarray,
        disturbance: Disturbance | list[Disturbance],
        dt: float,
        substeps: int = 1,
        transport: str = "wrench",
        link: Link | None = None,
        row_ids: np.ndarray | None = None,
        noise_std: np.ndarray | None = None,
        noise_seed: int | np.ndarray = 0,
        thrusters: np.ndarray | None = None,
    ) -> None:
        check_attitude(np.asarray(eta0))
        self.eta = np.array(eta0, dtype=float)
        self.sigma = np.array(sigma0, dtype=float)
        n = self.eta.shape[0]
        plist = params if isinstance(params, list) else [params] * n
        dlist = disturbance if isinstance(disturbance, list) else [disturbance] * n
        self.params = plist[0]
        self.models = np.ascontiguousarray(np.stack([p.vector for p in plist]))
        self.freqs = dlist[0].freqs
        self.d_const = np.ascontiguousarray(np.stack([d.const for d in dlist]))
        self.d_sin = np.ascontiguousarray(np.stack([d.a_sin for d in dlist]))
        self.d_cos = np.ascontiguousarray(np.stack([d.a_cos for d in dlist]))
        self.dt = dt
        self.substeps = substeps
        self.transport = transport
        self.link = link if link is not None else Link()
        self.row_ids = np.arange(n, dtype=np.int64) if row_ids is None else \
            np.asarray(row_ids, dtype=np.int64)
        # writable C-ordered copies: a broadcast view is read-only (and np.array of one keeps
        # its stride order), another type for the kernels and another compile
        self.noise_std = np.zeros((n, 5)) if noise_std is None else \
            np.array(np.broadcast_to(noise_std, (n, 5)), dtype=float, order="C")
        self.noise_seed = np.array(np.broadcast_to(np.asarray(noise_seed, dtype=np.int64), n),
                                   order="C")
        self._measured = np.zeros((n, 5))
        self.k = 0
        d = self.link.delay_steps
        self.held = np.zeros((n, 5))  # tau (N, N m) or u_eq (m/s^2, rad/s^2)
        self.ring_val = np.zeros((n, d + 1, 5))
        self.ring_mask = np.zeros((n, d + 1, 5), dtype=np.bool_)
        self.counters = np.zeros((n, 2), dtype=np.int64)  # offered, dropped (link)
        self.delivered = np.zeros(n, dtype=np.int64)  # messages applied (after the link)
        self._work = np.empty((RK4_WORK, 5))
        self._trig = np.empty((substeps, 3, self.freqs.shape[0], 2))
        self._all = np.ones(5, dtype=np.bool_)
        #: packed thruster layouts (N, A_ROWS, C) and the plant's thruster state, or None
        self.act = None if thrusters is None or thrusters.shape[1] == 0 else \
            np.ascontiguousarray(thrusters, dtype=float)
        self.thruster_state = None if self.act is None else \
            np.ascontiguousarray(np.stack([plant_state(a) for a in self.act]))

    @property
    def t(self) -> float:
        return self.k * self.dt

    def measured(self) -> np.ndarray:
        """Every vehicle's measured pose at the current step (m, rad): the true pose plus the
        sensor noise of this step (exactly the true pose without noise). Reused buffer."""
        measure_rows(self.eta, self.noise_std, self.noise_seed, self.row_ids, self.k,
                     self._measured)
        return self._measured

    @property
    def tau(self) -> np.ndarray:
        """The held body wrench (wrench transport)."""
        return self.held

    @property
    def offered(self) -> int:
        return int(self.counters[:, 0].sum())

    @property
    def dropped(self) -> int:
        return int(self.counters[:, 1].sum())

    def _offer(self, row: int, values: np.ndarray, mask: np.ndarray) -> None:
        L = self.link
        self.delivered[row] += offer_row(
            L.ideal, self.transport == "wrench", L.drop_probability, L.delay_steps, L.seed,
            int(self.row_ids[row]), self.k, values, mask, self.held[row], self.ring_val[row],
            self.ring_mask[row], self.counters[row])

    def offer_wrench(self, row: int, tau: np.ndarray) -> None:
        """A wrench message for vehicle ``row`` sent at the current step (through the link)."""
        self._offer(row, np.ascontiguousarray(tau, dtype=float), self._all)

    def offer_channel(self, row: int, channel: int, value: float) -> None:
        """One channel's new ``u_eq,j`` for vehicle ``row`` (channels transport)."""
        values = np.zeros(5)
        values[channel] = value
        mask = np.zeros(5, dtype=np.bool_)
        mask[channel] = True
        self._offer(row, values, mask)

    def cut_input(self, row: int) -> None:
        """Zero vehicle ``row``'s held input and forget what the link still carries for it
        (a command watchdog's thrusters-off): zero ``tau``, or zero ``u_eq``, which the plant
        turns into a zero wrench."""
        self.held[row] = 0.0
        self.ring_val[row] = 0.0
        self.ring_mask[row] = False

    def step(self) -> None:
        """Integrate from t_k to t_{k+1} with the held inputs (RK4, zero-order hold)."""
        L = self.link
        thr = self.act is not None
        if thr:  # the thrusters' plant (advance_row with thr True)
            bad = advance_rows_thrusters(
                L.ideal, L.delay_steps, self.k, self.t, self.freqs, self.models, self.eta,
                self.sigma, self.held, self.ring_val, self.ring_mask, self._trig, self.d_const,
                self.d_sin, self.d_cos, self.dt, self.substeps, self._work, self.delivered,
                self.act, self.thruster_state)
        else:
            # the twin without thrusters, as the loop and the controller choose theirs
            plain = plain_plant(self.transport == "wrench", thr)
            step = advance_rows_wrench if plain else advance_rows
            bad = step(L.ideal, self.transport == "wrench", L.delay_steps, self.k, self.t,
                       self.freqs, self.models, self.eta, self.sigma, self.held,
                       self.ring_val, self.ring_mask, self._trig, self.d_const, self.d_sin,
                       self.d_cos, self.dt, self.substeps, self._work, self.delivered)
        self.k += 1
        if bad >= 0:
            check_attitude(self.eta)
