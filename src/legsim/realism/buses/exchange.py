"""The robot side's per-step data movement in one compiled call: sensor readings onto the IMU and
joint-state buses, what the buses deliver into the robot-side readings, and the estimate into the
robot-side view of the state. (As a dozen numpy calls and two bus dispatches it cost ~25 µs per
physics step, a quarter of the whole step.)"""

from typing import NamedTuple

import numpy as np
from numba import njit

from legsim.realism.buses.channel import BusArrays, transfer_kernel


class Readings(NamedTuple):
    """Sensor readings as arrays: gyro_b (3,) [rad/s], accel_b (3,) [m/s²], q_rad (n,) [rad]."""

    gyro_b: np.ndarray
    accel_b: np.ndarray
    q_rad: np.ndarray


class Exchange(NamedTuple):
    """What :func:`exchange` moves: clock (1,) the time of this step [s] (the caller writes it),
    sent (Readings, the sensors' buffers), delivered (Readings, what the robot side receives),
    imu_payload (6,) scratch, and the IMU and joint-state buses (BusArrays)."""

    clock: np.ndarray
    sent: Readings
    delivered: Readings
    imu_payload: np.ndarray
    imu_bus: BusArrays
    joint_bus: BusArrays


class TrunkView(NamedTuple):
    """Joint angles and trunk state as arrays: q (n,) [rad], quat (4,), rpy (3,) [rad], angvel_b
    (3,) [rad/s], linvel_w (3,) [m/s], pos_w (3,) [m]."""

    q: np.ndarray
    quat: np.ndarray
    rpy: np.ndarray
    angvel_b: np.ndarray
    linvel_w: np.ndarray
    pos_w: np.ndarray


@njit(cache=True)
def exchange(x):
    """The IMU payload (gyro, accel) and the encoder angles of x.sent over their buses at
    x.clock[0] [s]; the delivered values into x.delivered (Exchange x). Returns (imu columns left,
    joint columns left): 0 means that bus needs a refill."""
    t_s, sent, delivered, payload = x.clock[0], x.sent, x.delivered, x.imu_payload
    payload[:3], payload[3:] = sent.gyro_b, sent.accel_b
    imu_left = transfer_kernel(t_s, payload, x.imu_bus)
    out = x.imu_bus.out
    delivered.gyro_b[:], delivered.accel_b[:] = out[:3], out[3:]
    joint_left = transfer_kernel(t_s, sent.q_rad, x.joint_bus)
    delivered.q_rad[:] = x.joint_bus.out
    return imu_left, joint_left


@njit(cache=True)
def refresh_view(source, view):
    """The robot-side view's joint angles and trunk state (TrunkView view) from source (TrunkView
    of the readings and the estimate, or of the truth)."""
    view.q[:], view.quat[:], view.rpy[:] = source.q, source.quat, source.rpy
    view.angvel_b[:], view.linvel_w[:], view.pos_w[:] = source.angvel_b, source.linvel_w, source.pos_w
