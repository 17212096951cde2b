"""Forward and inverse kinematics of one 6-DOF biped leg (Kajita et al., *Introduction to Humanoid
Robotics*, §2.5), torso frame in, sole frame out.

Chain: hip point h, Rz(q0) Rx(q1) Ry(q2), thigh A down to the knee, Ry(q3), shank B down to the
ankle, Ry(q4) Rx(q5), sole ``ankle_height`` below the ankle. The hip axes meet in one point and so
do the ankle axes, which makes the inverse closed-form. With r = R_footᵀ (p_hip − p_ankle) (the hip
seen from the ankle, foot frame) and C = |r|:

    q3 = acos((C² − A² − B²) / (2AB))                         (knee, ≥ 0)
    q5 = atan2(r_y, r_z), taken into [−π/2, π/2]               (ankle roll)
    q4 = atan2(−r_x, r_y sin q5 + r_z cos q5) − atan2(A sin q3, A cos q3 + B)   (ankle pitch)
    Rz(q0) Rx(q1) Ry(q2) = R_torsoᵀ R_foot Rx(q5)ᵀ Ry(q3 + q4)ᵀ = M
    q0 = atan2(−M01, M11),  q1 = atan2(M21, √(M01² + M11²)),  q2 = atan2(−M20, M22)

Outside the reachable set (C > A + B, or a target the clamped knee cannot reach) the closed form
seeds a damped-least-squares refinement on the 6-D pose error.
"""

import numpy as np
from numba import njit

from legsim.core.biped_geometry import BipedLegGeometry
from legsim.core.linalg3 import matmul3

DLS_DAMPING = 1e-4
DLS_ITERATIONS = 30


@njit(cache=True)
def rot_x(a):
    """(3, 3) rotation by a [rad] about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@njit(cache=True)
def rot_y(a):
    """(3, 3) rotation by a [rad] about y."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@njit(cache=True)
def rot_z(a):
    """(3, 3) rotation by a [rad] about z."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def leg_frames(q: np.ndarray, geo: BipedLegGeometry, leg: int):
    """Positions (7, 3) [m] and rotations (7, 3, 3) of the leg's frames, torso frame: hip-yaw,
    hip-roll, thigh (all at the hip point), shank (knee), ankle-pitch, foot (ankle) and sole.
    q: (6,) joint angles [rad]."""
    pos, rot = np.zeros((7, 3)), np.zeros((7, 3, 3))
    p, r = geo.hip_pos_b[leg].astype(float), np.eye(3)
    for i, joint_rot in enumerate((rot_z(q[0]), rot_x(q[1]), rot_y(q[2]))):
        r = r @ joint_rot
        pos[i], rot[i] = p, r
    p = p + r @ np.array([0.0, 0.0, -geo.thigh_length])
    r = r @ rot_y(q[3])
    pos[3], rot[3] = p, r
    p = p + r @ np.array([0.0, 0.0, -geo.shank_length])
    r = r @ rot_y(q[4])
    pos[4], rot[4] = p, r
    r = r @ rot_x(q[5])
    pos[5], rot[5] = p, r
    pos[6], rot[6] = p + r @ np.array([0.0, 0.0, -geo.ankle_height]), r
    return pos, rot


def leg_fk(q: np.ndarray, geo: BipedLegGeometry, leg: int) -> tuple[np.ndarray, np.ndarray]:
    """Sole pose in the torso frame: position (3,) [m] and rotation (3, 3). q: (6,) [rad]."""
    pos, rot = leg_frames(q, geo, leg)
    return pos[6], rot[6]


def leg_ik(sole_pos_b: np.ndarray, sole_rot_b: np.ndarray, geo: BipedLegGeometry, leg: int) -> tuple[np.ndarray, bool]:
    """Joint angles (6,) [rad] that put the sole at sole_pos_b (3,) [m] with rotation sole_rot_b
    (3, 3), both in the torso frame; and whether the closed form was exact (False: the pose was out
    of reach and the result is the damped-least-squares best fit)."""
    q = np.empty(6)
    exact = closed_form_ik(sole_pos_b, sole_rot_b, geo.hip_pos_b[leg], geo.thigh_length, geo.shank_length,
                           geo.ankle_height, q)
    if not exact:
        q = leg_ik_dls(sole_pos_b, sole_rot_b, geo, leg, q)
    return q, exact


@njit(cache=True)
def closed_form_ik(sole_pos_b, sole_rot_b, hip_pos_b, a, b, ankle_height, q):
    """The module's closed form into q (6,) [rad] for the sole pose sole_pos_b (3,) [m], sole_rot_b
    (3, 3) (torso frame), hip point hip_pos_b (3,) [m], thigh a, shank b, ankle height [m]; returns
    whether it is exact (the knee's cosine in [−1, 1]; else the knee is clamped)."""
    r = np.empty(3)
    for i in range(3):  # r = R_footᵀ (p_hip − p_ankle), p_ankle = sole + R_foot (0, 0, ankle_height)
        r[i] = 0.0
        for j in range(3):
            r[i] += sole_rot_b[j, i] * (hip_pos_b[j] - (sole_pos_b[j] + sole_rot_b[j, 2] * ankle_height))
    c = np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    cos_knee = (c * c - a * a - b * b) / (2.0 * a * b)
    knee = np.arccos(min(max(cos_knee, -1.0), 1.0))
    roll = np.arctan2(r[1], r[2])
    if abs(roll) > np.pi / 2:  # the hip below the ankle in the foot frame: r = (v_x, v_z sin q5, v_z cos q5), v_z < 0
        roll -= np.copysign(np.pi, roll)
    v_z = r[1] * np.sin(roll) + r[2] * np.cos(roll)
    pitch = np.arctan2(-r[0], v_z) - np.arctan2(a * np.sin(knee), a * np.cos(knee) + b)
    m = matmul3(matmul3(sole_rot_b, rot_x(-roll)), rot_y(-(knee + pitch)))  # R_foot Rx(q5)ᵀ Ry(q3 + q4)ᵀ
    q[0] = np.arctan2(-m[0, 1], m[1, 1])
    q[1] = np.arctan2(m[2, 1], np.hypot(m[0, 1], m[1, 1]))
    q[2] = np.arctan2(-m[2, 0], m[2, 2])
    q[3], q[4], q[5] = knee, pitch, roll
    return -1.0 <= cos_knee <= 1.0


def pose_error(q: np.ndarray, sole_pos_b: np.ndarray, sole_rot_b: np.ndarray, geo: BipedLegGeometry, leg: int) -> np.ndarray:
    """(6,) target minus reached: position [m] and rotation vector [rad] (torso frame)."""
    p, r = leg_fk(q, geo, leg)
    e_rot = sole_rot_b @ r.T
    angle_axis = 0.5 * np.array([e_rot[2, 1] - e_rot[1, 2], e_rot[0, 2] - e_rot[2, 0], e_rot[1, 0] - e_rot[0, 1]])
    return np.concatenate([sole_pos_b - p, angle_axis])


def leg_ik_dls(sole_pos_b, sole_rot_b, geo: BipedLegGeometry, leg: int, q0: np.ndarray) -> np.ndarray:
    """Damped least squares Δq = Jᵀ(J Jᵀ + λ I)⁻¹ e from q0 (6,), numerical Jacobian (6, 6), clipped to
    the joint range; a step is kept only if it lowers |e| (else λ grows ×10, Levenberg-Marquardt):
    the best fit for unreachable targets."""
    lo, hi = geo.q_lower[leg], geo.q_upper[leg]
    q, damping, eps = np.clip(q0, lo, hi), DLS_DAMPING, 1e-7
    e = pose_error(q, sole_pos_b, sole_rot_b, geo, leg)
    for _ in range(DLS_ITERATIONS):
        jac = np.empty((6, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = eps
            jac[:, j] = (e - pose_error(q + dq, sole_pos_b, sole_rot_b, geo, leg)) / eps
        trial = np.clip(q + jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(6), e), lo, hi)
        e_trial = pose_error(trial, sole_pos_b, sole_rot_b, geo, leg)
        if e_trial @ e_trial < e @ e:
            q, e, damping = trial, e_trial, damping / 10.0
        else:
            damping *= 10.0
    return q
