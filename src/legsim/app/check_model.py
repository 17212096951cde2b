"""``legsim check-model ROBOT``: can this robot be simulated, and can its motors hold it up?

The report: total and per-link masses, the inertia repairs of the import, joint names that
contradict the legs' positions, how the file was read (its trunk frame, joints whose angle
legsim counts with another sign or zero), joint ranges and motor limits, the leg mapping and
foot points, the standing height, the standing torques and the torque margin, and M(q) over a
grid of leg postures.

- Standing torques: the joint rows of M q̈ + C q̇ + G = τ + Σ Jᵢᵀ Fᵢ at rest (q̇ = q̈ = 0) with
  the weight shared equally by the four feet, F_i = m g / 4 ẑ (control/feedforward.py), at the
  standing pose the run starts from. Torque margin = the motors' stall torque at standstill,
  min(Kt·N·I_max, Kt·N·V/R), over the largest standing torque: below 1 the motors cannot hold
  the robot standing (exit 1).
- M(q): at every posture of a grid of abad × hip × knee angles (the same on all legs, inside the
  joint ranges) M must be symmetric and positive definite (exit 1 if not); its condition number
  (2-norm, eigenvalue ratio) is reported for the whole matrix (whose trunk rows mix kg and
  kg·m², so its number is large on any robot) and for the 12 × 12 joint block the joint
  controllers see, with how many postures have a joint block above 100 (seed 003 §2.3 switches
  controller mode above 100).
"""

from dataclasses import dataclass

import numpy as np

from legsim.control.feedforward import gravity_feedforward
from legsim.core.config import Config
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.physics.model.import_file import zero_pose
from legsim.sim.rig import assemble
from legsim.task.quadruped.posture import ALL_STANCE

GRID_POINTS = 3  # per joint kind: 27 postures
COND_SWITCH = 100.0  # seed 003 §2.3
SYMMETRY_TOL = 1e-9  # relative to max |M|


@dataclass(frozen=True)
class CheckResult:
    """report: the JSON-ready dict; ok: whether the robot can be simulated standing."""

    report: dict
    ok: bool


def check_model(cfg: Config) -> CheckResult:
    """Build ``cfg``'s robot and check it (module docstring)."""
    rig = assemble(cfg)
    plant, desc = rig.plant, rig.robot.description
    pose = zero_pose(plant.model)
    motor = rig.robot.motor(cfg)
    stall_nm = min(motor.peak_torque, motor.kt * motor.gear_ratio * motor.supply_voltage / motor.resistance)
    qpos = rig.qpos0
    standing = _standing_torque(plant, qpos, desc.total_mass)
    margin = stall_nm / max(float(np.abs(standing).max()), 1e-12)
    mass_matrix = _mass_matrix_grid(plant, qpos, desc.legs)
    problems = []
    if margin < 1.0:
        problems.append(f"motors too weak to stand: stall torque {stall_nm:.3g} N·m < standing torque "
                        f"{np.abs(standing).max():.3g} N·m (margin {margin:.2f})")
    if not mass_matrix["spd"]:
        problems.append("M(q) is not symmetric positive definite at some posture")
    report = {
        "robot": cfg.robot.source,
        "total_mass_kg": round(desc.total_mass, 6),
        "link_masses_kg": {k: round(v, 6) for k, v in pose.link_mass.items()},
        "inertia_repairs": list(getattr(desc, "repairs", [])),
        "mapping_warnings": list(getattr(desc, "warnings", [])),
        "import_notes": list(getattr(desc, "notes", [])),
        "joints": _joints(desc, pose),
        "motor": {"peak_torque_nm": motor.peak_torque, "stall_torque_nm": stall_nm,
                  "no_load_speed_rad_s": motor.no_load_speed, "gear_ratio": motor.gear_ratio},
        "legs": _legs(desc, pose),
        "ik": "analytic abad-hip-knee" if desc.legs.analytic else
              f"numeric (damped least squares): {getattr(desc, 'ik_note', '')}",
        "standing": {
            "height_m": cfg.gait.body_height,
            "torque_nm": dict(zip(JOINT_NAMES, np.round(standing, 4).tolist())),
            "max_torque_nm": float(np.abs(standing).max()),
            "torque_margin": margin,
        },
        "mass_matrix": mass_matrix,
        "ok": not problems,
        "problems": problems,
    }
    return CheckResult(report, not problems)


def _standing_torque(plant, qpos: np.ndarray, total_mass: float) -> np.ndarray:
    plant.set_state(qpos)
    plant.begin_step()
    state = plant.observe(mass_matrix=False)
    return gravity_feedforward(state.bias, state.foot_jac_w, ALL_STANCE, total_mass, plant.dof_idx).copy()


def _mass_matrix_grid(plant, qpos: np.ndarray, geo) -> dict:
    """SPD check and condition numbers of M(q) over the posture grid."""
    kinds = []
    for j, (low, high) in enumerate(((-0.4, 0.4), (-0.6, 1.4), (-2.4, -0.6))):
        lo = max(low, float(geo.q_lower[:, j].max()))
        hi = min(high, float(geo.q_upper[:, j].min()))
        kinds.append(np.linspace(lo, hi, GRID_POINTS))
    dofs = plant.dof_idx
    conds, joint_conds, min_eig, worst_asym = [], [], np.inf, 0.0
    for abad in kinds[0]:
        for hip in kinds[1]:
            for knee in kinds[2]:
                q = qpos.copy()
                q[plant.qpos_idx] = np.tile([abad, hip, knee], len(LEGS))
                plant.set_state(q)
                plant.begin_step()
                m = plant.observe(mass_matrix=True).mass_matrix.copy()
                worst_asym = max(worst_asym, float(np.abs(m - m.T).max() / np.abs(m).max()))
                eig = np.linalg.eigvalsh(0.5 * (m + m.T))
                min_eig = min(min_eig, float(eig[0]))
                conds.append(float(eig[-1] / eig[0]) if eig[0] > 0 else np.inf)
                block = np.linalg.eigvalsh(m[np.ix_(dofs, dofs)])
                joint_conds.append(float(block[-1] / block[0]) if block[0] > 0 else np.inf)
    return {
        "postures": len(conds),
        "spd": bool(min_eig > 0 and worst_asym <= SYMMETRY_TOL),
        "min_eigenvalue": min_eig,
        "max_asymmetry": worst_asym,
        "cond_max": max(conds),
        "cond_min": min(conds),
        "cond_joint_max": max(joint_conds),
        "cond_joint_min": min(joint_conds),
        "postures_joint_cond_above_100": int(sum(c > COND_SWITCH for c in joint_conds)),
    }


def _joints(desc, pose) -> list[dict]:
    mapping = getattr(desc, "mapping", {n: n for n in JOINT_NAMES})
    effort = getattr(desc, "effort_nm", np.full(len(JOINT_NAMES), np.nan))
    velocity = getattr(desc, "velocity_rad_s", np.full(len(JOINT_NAMES), np.nan))
    return [
        {"joint": name, "file_joint": mapping[name], "lower_rad": _num(pose.q_lower[i]),
         "upper_rad": _num(pose.q_upper[i]), "file_effort_nm": _num(effort[i]), "file_velocity_rad_s": _num(velocity[i])}
        for i, name in enumerate(JOINT_NAMES)
    ]


def _legs(desc, pose) -> dict:
    feet = getattr(desc, "feet", {leg: f"{leg}_shank" for leg in LEGS})
    return {leg: {"foot_link": feet[leg], "foot_b_m": np.round(pose.foot_b[i], 6).tolist(),
                  "foot_radius_m": desc.legs.foot_radius, "hip_b_m": np.round(desc.legs.hip_pos_b[i], 6).tolist()}
            for i, leg in enumerate(LEGS)}


def _num(value: float) -> float | None:
    """The value, or None (JSON null) where it is unset (nan) or unlimited (±inf)."""
    return None if not np.isfinite(value) else float(value)


def summary_lines(report: dict) -> list[str]:
    """The human-readable report, one fact a line."""
    st, mm, motor = report["standing"], report["mass_matrix"], report["motor"]
    lines = [f"robot           {report['robot']}",
             f"total mass      {report['total_mass_kg']:.3f} kg"]
    lines += [f"  link {name:<22} {mass:8.4f} kg" for name, mass in report["link_masses_kg"].items()]
    lines += [f"inertia repair  {r}" for r in report["inertia_repairs"]] or ["inertia repairs none"]
    lines += [f"mapping warning {w}" for w in report["mapping_warnings"]]
    lines += [f"import note     {n}" for n in report["import_notes"]]
    for j in report["joints"]:
        limits = f"effort {j['file_effort_nm']} N·m, velocity {j['file_velocity_rad_s']} rad/s"
        span = ("unlimited" if j["lower_rad"] is None else
                f"[{j['lower_rad']:+.3f}, {j['upper_rad']:+.3f}] rad")  # a joint has both limits or none
        lines.append(f"  {j['joint']:<8} = {j['file_joint']:<20} {span}, file {limits}")
    lines.append(f"motors          peak {motor['peak_torque_nm']:.3g} N·m, stall {motor['stall_torque_nm']:.3g} N·m, "
                 f"no-load {motor['no_load_speed_rad_s']:.3g} rad/s (gear {motor['gear_ratio']:g})")
    for leg, info in report["legs"].items():
        lines.append(f"  foot {leg} on {info['foot_link']:<14} at {info['foot_b_m']} m (q = 0), r = "
                     f"{info['foot_radius_m']:g} m; hip at {info['hip_b_m']} m")
    lines.append(f"IK              {report['ik']}")
    lines.append(f"standing height {st['height_m']:.3f} m, largest standing torque {st['max_torque_nm']:.3f} N·m, "
                 f"torque margin {st['torque_margin']:.2f}")
    lines.append(f"M(q)            {'SPD' if mm['spd'] else 'NOT SPD'} at {mm['postures']} postures (min eigenvalue "
                 f"{mm['min_eigenvalue']:.3g}); cond {mm['cond_min']:.3g}..{mm['cond_max']:.3g}, joint block "
                 f"{mm['cond_joint_min']:.3g}..{mm['cond_joint_max']:.3g} ({mm['postures_joint_cond_above_100']} above 100)")
    lines += [f"PROBLEM         {p}" for p in report["problems"]] or ["result          ok: the robot can be simulated"]
    return lines
