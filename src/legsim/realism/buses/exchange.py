"""The robot side's per-step data movement in one compiled call: sensor readings onto the IMU and
joint-state buses, what the buses deliver into the robot-side readings, and the estimate into the
robot-side view of the state. (As a dozen numpy calls and two bus dispatches it cost ~25 µs per
physics step, a quarter of the whole step.)"""

from numba import njit

from legsim.realism.buses.channel import transfer_kernel


@njit(cache=True)
def exchange(t_s, gyro, accel, q_enc, imu_payload, imu_bus, joint_bus, d_gyro, d_accel, d_q):
    """IMU payload (gyro, accel) and encoder angles over their buses at t_s [s]; the delivered
    values into d_gyro, d_accel (3,), d_q (n,). imu_bus, joint_bus: BusChannel.kernel_args().
    Returns (imu columns left, joint columns left): 0 means that bus needs a refill."""
    imu_payload[:3], imu_payload[3:] = gyro, accel
    ring, meta, state, coef, rand, out = imu_bus
    imu_left = transfer_kernel(t_s, imu_payload, ring, meta, state, coef, rand, out)
    d_gyro[:], d_accel[:] = out[:3], out[3:]
    ring, meta, state, coef, rand, out = joint_bus
    joint_left = transfer_kernel(t_s, q_enc, ring, meta, state, coef, rand, out)
    d_q[:] = out
    return imu_left, joint_left


@njit(cache=True)
def refresh_view(q, quat, rpy, angvel, linvel, pos, v_q, v_quat, v_rpy, v_angvel, v_linvel, v_pos):
    """The robot-side view's joint angles and trunk state from the readings and the estimate."""
    v_q[:], v_quat[:], v_rpy[:] = q, quat, rpy
    v_angvel[:], v_linvel[:], v_pos[:] = angvel, linvel, pos
