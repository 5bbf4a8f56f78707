"""Body wrench ``tau = [X, Y, Z, M, N]`` as ``geometry_msgs/WrenchStamped`` and one channel's
held input ``u_eq,j`` as ``geometry_msgs/AccelStamped``.

Wrench: frame ``<vehicle>/base_link_frd`` (body, forward-starboard-down); force = (X, Y, Z)
in N; torque = (K, M, N) in N m with roll moment K = 0 (roll is not modelled; a non-zero K is
rejected). With ``ros.frames: enu`` the same wrench in ``<vehicle>/base_link`` (forward-left-up,
REP-103): force ``(X, -Y, -Z)``, torque ``(0, -M, -N)``
(:func:`~msgs_adapters.frames.frd_to_flu_wrench`); a wrench in the other convention's frame is
refused. Channel message: frame ``world_ned``; the value sits in its natural slot:
x -> linear.x, y -> linear.y, z -> linear.z (m/s^2), theta -> angular.y, psi -> angular.z
(rad/s^2); every other slot is 0.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import AccelStamped, WrenchStamped

from msgs_adapters.errors import BadMessageError
from msgs_adapters.frames import (
    WORLD_FRAME,
    Frames,
    body_frame,
    body_frame_flu,
    body_frame_of,
    flu_to_frd_wrench,
    frd_to_flu_wrench,
    wrong_frame,
)
from msgs_adapters.raw import RawWriter
from msgs_adapters.stamps import ns_to_step, stamp_ns, step_stamp
from msgs_adapters.vectors import floats

__all__ = ["CHANNEL_SLOTS", "body_frame", "channel_to_msg", "msg_to_channel", "msg_to_wrench",
           "wrench_to_bytes", "wrench_to_msg", "wrench_writer"]

#: (vector, component) of AccelStamped.accel holding channel j.
CHANNEL_SLOTS: tuple[tuple[str, str], ...] = (
    ("linear", "x"), ("linear", "y"), ("linear", "z"), ("angular", "y"), ("angular", "z"))


def _slots(tau: np.ndarray, frames: Frames) -> tuple[float, ...]:
    """(fx, fy, fz, mx, my, mz) of the 5-DOF wrench ``tau`` in the frame of ``frames``."""
    t = floats(tau)
    force = (t[0], t[1], t[2])
    moment = (0.0, t[3], t[4])
    if frames == "enu":
        force, moment = frd_to_flu_wrench(force, moment)
    return (*force, *moment)


def wrench_to_msg(step: int, dt_ns: int, vehicle: str, tau: np.ndarray,
                  out: WrenchStamped | None = None, frames: Frames = "ned") -> WrenchStamped:
    """The body wrench ``tau = [X, Y, Z, M, N]`` (N, N m; FRD) of ``vehicle`` at step ``step``,
    written in the body frame of ``frames`` (``out`` is filled in place if given)."""
    msg = out if out is not None else WrenchStamped()
    step_stamp(step, dt_ns, msg.header.stamp)
    msg.header.frame_id = body_frame_of(vehicle, frames)
    f, t = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, t.x, t.y, t.z = _slots(tau, frames)
    return msg


def wrench_writer(vehicle: str, frames: Frames = "ned") -> RawWriter:
    return RawWriter(wrench_to_msg(0, 1, vehicle, np.zeros(5), frames=frames))


def wrench_to_bytes(step: int, dt_ns: int, tau: np.ndarray, w: RawWriter,
                    frames: Frames = "ned") -> bytes:
    """The CDR payload :func:`wrench_to_msg` would give (``w`` from :func:`wrench_writer`
    with the same ``frames``)."""
    w.values[0:6] = _slots(tau, frames)
    return w.pack(step * dt_ns)


def msg_to_wrench(msg: WrenchStamped, dt_ns: int, frames: Frames = "ned",
                  vehicle: str | None = None) -> tuple[int, np.ndarray]:
    """(step, tau) of a wrench, ``tau`` FRD whatever ``frames`` it was written in;
    :class:`BadMessageError` if non-finite, with a roll moment, or (``vehicle`` given) in
    the body frame of the other convention."""
    step = ns_to_step(stamp_ns(msg.header.stamp), dt_ns, "wrench")
    if vehicle is not None:
        why = wrong_frame(msg.header.frame_id, frames, body_frame(vehicle),
                          body_frame_flu(vehicle))
        if why is not None:
            raise BadMessageError("wrench", why, step)
    f, t = msg.wrench.force, msg.wrench.torque
    force, moment = (f.x, f.y, f.z), (t.x, t.y, t.z)
    if frames == "enu":
        force, moment = flu_to_frd_wrench(force, moment)
    fin = math.isfinite
    if not (fin(force[0]) and fin(force[1]) and fin(force[2]) and fin(moment[0])
            and fin(moment[1]) and fin(moment[2])):
        raise BadMessageError("wrench", "not finite", step)
    tau = np.array([force[0], force[1], force[2], moment[1], moment[2]])
    if moment[0] != 0.0:
        raise BadMessageError("wrench", "roll moment torque.x must be 0 (roll is not modelled)",
                              step)
    return step, tau


def channel_to_msg(step: int, dt_ns: int, channel: int, value: float) -> AccelStamped:
    msg = AccelStamped()
    step_stamp(step, dt_ns, msg.header.stamp)
    msg.header.frame_id = WORLD_FRAME
    vec, comp = CHANNEL_SLOTS[channel]
    setattr(getattr(msg.accel, vec), comp, float(value))
    return msg


def msg_to_channel(msg: AccelStamped, dt_ns: int, channel: int) -> tuple[int, float]:
    """(step, u_eq,j) of channel ``channel``'s message."""
    step = ns_to_step(stamp_ns(msg.header.stamp), dt_ns, "channel")
    vec, comp = CHANNEL_SLOTS[channel]
    value = getattr(getattr(msg.accel, vec), comp)
    if not math.isfinite(value):
        raise BadMessageError("channel", "not finite", step)
    return step, float(value)
