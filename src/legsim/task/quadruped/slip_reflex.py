"""Slip detection and the planner's slip reflex (seed 002 §5: slip detection and replanning).

Detection, per stance foot at each planner tick, from what the robot measures: the foot's
velocity in the world from the leg kinematics carried by the estimated trunk motion,

    v_foot = v̂_trunk + R̂ (ω̂ × p_b + J(q) q̇)        (p_b, J: leg FK and Jacobian, trunk frame)

its part along the ground (the estimated plane's normal n removed) is the speed over the ground;
its difference from the mean of the other loaded stance feet is the relative sliding speed, free
of the trunk velocity estimate's error (a few 0.1 m/s while the feet land), which all feet share.
The foot force sensor's F gives the friction utilisation |F − (F·n) n| / (F·n). A loaded stance foot
(F·n above ``MIN_LOAD_FRACTION`` of the body weight, in stance for ``SETTLE_TICKS`` planner ticks:
the difference quotient of the landing tick is no sliding speed) slips when its relative sliding speed
exceeds ``SLIP_SPEED_MPS``, its speed over the ground ``DRIFT_SPEED_MPS`` (all feet sliding
together) or its utilisation ``MAX_UTILISATION``; the flag is a column per foot
(``<leg>_slip_flag``).

Reflex (``gait.slip_reflex``): the reflex level s ∈ [0, 1] jumps to 1 at a flag and falls back to
0 linearly over ``RECOVER_S`` after the last one. The planner then walks at (1 − ``SLOW_DOWN``·s)
of the command (shorter steps: the stride is the speed times the stance time), widens the stance
by ``WIDEN_M``·s on each side.
"""

import numpy as np

from legsim.core.rotations import quat_to_rot

SLIP_SPEED_MPS = 0.10  # [m/s] a loaded stance foot's speed relative to the other stance feet that counts as a slip
DRIFT_SPEED_MPS = 0.5  # [m/s] its speed over the ground (the trunk's velocity estimate's error included) that does
SETTLE_TICKS = 2  # planner ticks of stance before a foot is judged (the landing's own transient)
MAX_UTILISATION = 1.0  # [-] |F_t| / F_n of a loaded stance foot that counts as a slip (near concrete's μs 1.2)
MIN_LOAD_FRACTION = 0.15  # [-] of the body weight: lighter feet are landing or lifting, not flagged
RECOVER_S = 1.5  # [s] from the last flag until the reflex has faded out
SLOW_DOWN = 0.6  # [-] fraction of the command taken away at full reflex
WIDEN_M = 0.03  # [m] extra stance width each side at full reflex


class SlipReflex:
    """Per-foot slip flags and the reflex level. body_weight_n: m g [N]; respond: whether the
    planner responds (``gait.slip_reflex``; the flags are computed either way)."""

    def __init__(self, body_weight_n: float, respond: bool):
        self.min_load_n = MIN_LOAD_FRACTION * body_weight_n
        self.respond = respond
        self.flags = np.zeros(4, dtype=bool)
        self.speed_mps = np.zeros(4)  # sliding speed relative to the other loaded stance feet [m/s]
        self.utilisation = np.zeros(4)  # |F_t| / F_n per foot [-]
        self.level = 0.0
        self._stance_ticks = np.zeros(4, dtype=np.int64)
        self._last_flag_s = -np.inf

    def observe(self, t_s: float, feet_b: np.ndarray, feet_vel_b: np.ndarray, stance: np.ndarray,
                base_vel_w: np.ndarray, base_quat: np.ndarray, angvel_b: np.ndarray, force_w: np.ndarray,
                normal_w: np.ndarray) -> None:
        """feet_b, feet_vel_b (4, 3): foot centres relative to the trunk and their rates J q̇, trunk
        frame [m], [m/s]; stance (4,) bool planned support; the estimated trunk velocity (3,)
        [m/s], attitude quaternion (4,), body rates (3,) [rad/s]; force_w (4, 3) the foot forces on
        the robot, world [N]; normal_w (3,) the ground's unit normal, world."""
        rot = quat_to_rot(np.asarray(base_quat, dtype=float))
        vel_w = base_vel_w + (np.cross(angvel_b, feet_b) + feet_vel_b) @ rot.T
        along = vel_w - np.outer(vel_w @ normal_w, normal_w)
        normal_n = force_w @ normal_w
        tangential = np.linalg.norm(force_w - np.outer(normal_n, normal_w), axis=1)
        self._stance_ticks[:] = np.where(stance, self._stance_ticks + 1, 0)
        loaded = (self._stance_ticks >= SETTLE_TICKS) & (normal_n > self.min_load_n)
        self.speed_mps[:] = _relative_speeds(along, loaded)
        self.utilisation[:] = np.where(loaded, tangential / np.maximum(normal_n, 1e-9), 0.0)
        drifting = np.linalg.norm(along, axis=1) > DRIFT_SPEED_MPS
        self.flags[:] = loaded & ((self.speed_mps > SLIP_SPEED_MPS) | drifting | (self.utilisation > MAX_UTILISATION))
        if self.flags.any():
            self._last_flag_s = t_s
        self.level = float(np.clip(1.0 - (t_s - self._last_flag_s) / RECOVER_S, 0.0, 1.0)) if self.respond else 0.0

    def command(self, command: np.ndarray) -> np.ndarray:
        """The velocity command (3,) scaled down by the reflex."""
        return command * (1.0 - SLOW_DOWN * self.level) if self.level > 0.0 else command

    def widening_m(self) -> float:
        """Extra stance width each side [m]."""
        return WIDEN_M * self.level


def _relative_speeds(vel_w: np.ndarray, loaded: np.ndarray) -> np.ndarray:
    """(4,) |v_i − mean of v_j over the other loaded feet j| for loaded feet (0 for the others, and
    for a foot loaded alone) [m/s]; vel_w (4, 3) foot velocities along the ground [m/s]."""
    speeds = np.zeros(4)
    for i in np.flatnonzero(loaded):
        others = loaded.copy()
        others[i] = False
        if others.any():
            speeds[i] = np.linalg.norm(vel_w[i] - vel_w[others].mean(axis=0))
    return speeds
