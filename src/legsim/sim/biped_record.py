"""The biped's log row (sim.biped_loop.COLUMNS) as one compiled kernel: at 200 Hz the dozen numpy
calls and the tuple of numpy scalars it replaces cost ~80 µs a row.

Stability state of the row: the measured ZMP is the COP of the contact forces (task.balance's
p = Σ F_z,i r_i / Σ F_z,i over compressive F_z), its margin is task.balance.support_margin in the
support polygon of the sole corners of every foot whose normal forces sum above ``loaded_n``.
"""

import numpy as np
from numba import njit

from legsim.task.balance import center_of_pressure, support_margin


@njit(cache=True)
def write_row(row, t_s, com_ref_w, zmp_ref_w, tracking_rms_rad, tau_peak_nm, base_pos_w, base_rpy, com_w, points_w,
              forces_w, foot_pos_w, points_per_foot, loaded_n, inside_margin_m):
    """Fill row (21,) in COLUMNS order. t_s [s]; base_pos_w (3,) [m]; base_rpy (3,) torso roll,
    pitch, yaw [rad]; com_w (3,) [m]; com_ref_w (≥ 2,),
    zmp_ref_w (2,) [m]; points_w, forces_w (n, 3) contact points [m] and forces [N] (COP);
    foot_pos_w (n, 3) sole corners [m] (polygon), n = 2·points_per_foot; loaded_n [N];
    inside_margin_m [m]; tracking_rms_rad [rad]; tau_peak_nm [N·m]."""
    n = points_w.shape[0]
    zmp, _ = center_of_pressure(points_w, forces_w)
    zmp_x, zmp_y = zmp[0], zmp[1]
    fz_feet = np.zeros(2)
    for i in range(n):
        fz_feet[i // points_per_foot] += forces_w[i, 2]
    polygon = np.empty((n, 2))
    m = 0
    for i in range(n):
        if fz_feet[i // points_per_foot] > loaded_n:
            polygon[m, 0], polygon[m, 1] = foot_pos_w[i, 0], foot_pos_w[i, 1]
            m += 1
    margin = support_margin(polygon[:m], zmp_x, zmp_y)
    row[0] = t_s
    row[1:4] = base_pos_w
    row[4:7] = com_w
    row[7:9] = com_ref_w[:2]
    row[9], row[10] = zmp_x, zmp_y
    row[11:13] = zmp_ref_w
    row[13] = margin
    row[14] = 1.0 if margin >= inside_margin_m else 0.0
    row[15], row[16] = fz_feet[0], fz_feet[1]
    row[17], row[18] = tracking_rms_rad, tau_peak_nm
    row[19], row[20] = base_rpy[0], base_rpy[1]
