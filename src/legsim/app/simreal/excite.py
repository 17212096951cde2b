"""``legsim excite``: joint reference trajectories for a bench identification (analysis/excitation.py)
around the robot's standing pose, within its joint ranges and torque limit, as a table a real robot
can play and the twin can replay (``legsim replay-log FILE --drive reference --set
robot.fixed_base=true``): time_s and every joint's ``<joint>_qref_rad``, with ``<joint>_q_rad``
the same values (the angles the twin starts from and is compared with)."""

from pathlib import Path

import numpy as np

from legsim.analysis.excitation import SIGNALS, safe_amplitude, unit_signal
from legsim.core.config import Config
from legsim.core.errors import LegsimInputError
from legsim.sim.rig import assemble


def pick_joints(spec: str, joint_names: tuple[str, ...], legs: tuple[str, ...]) -> list[str]:
    """``FL_hip``, ``FL_hip,FL_knee`` or a leg ``FL`` (its joints) -> joint names."""
    joints = []
    for item in (s.strip() for s in spec.split(",")):
        if item in legs:
            joints += [j for j in joint_names if j.startswith(item + "_")]
        elif item in joint_names:
            joints.append(item)
        else:
            raise LegsimInputError(f"--joint {item!r}: allowed: a joint ({', '.join(joint_names[:3])}, …) or a leg "
                                   f"({', '.join(legs)}), comma-separated")  # fmt: skip
    return list(dict.fromkeys(joints))


def excitation(cfg: Config, joints: list[str], signal: str, duration_s: float, amplitude_rad: float,
               f0_hz: float, f1_hz: float) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """(columns at the control rate, the amplitude [rad] each excited joint got)."""
    if signal not in SIGNALS:
        raise LegsimInputError(f"--signal {signal!r}; allowed: {', '.join(SIGNALS)}")
    if not 0 < f0_hz < f1_hz <= 0.25 / cfg.sim.control_dt:
        raise LegsimInputError(f"--f0 {f0_hz:g} / --f1 {f1_hz:g} Hz: need 0 < f0 < f1 <= {0.25 / cfg.sim.control_dt:g} "
                               "(a quarter of the control rate)")  # fmt: skip
    if not 4 * cfg.sim.control_dt < duration_s <= 3600:
        raise LegsimInputError(f"--duration {duration_s:g} s: allowed up to 3600 s")
    rig = assemble(cfg)
    names = rig.robot.layout.joint_names
    q0 = rig.qpos0[rig.plant.qpos_idx]
    model = rig.joint_model
    time_s = np.arange(0.0, duration_s + 1e-9, cfg.sim.control_dt)
    columns, amplitudes = {"time_s": time_s}, {}
    for j, name in enumerate(names):
        q = np.full_like(time_s, q0[j])
        if name in joints:
            amplitudes[name] = safe_amplitude(amplitude_rad, q0[j], model.q_lower[j], model.q_upper[j],
                                              model.inertia[j], model.torque_limit[j], f1_hz)  # fmt: skip
            q += amplitudes[name] * unit_signal(signal, time_s, f0_hz, f1_hz, seed=j)
        columns[f"{name}_qref_rad"], columns[f"{name}_q_rad"] = q, q.copy()
    return columns, amplitudes


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    import pyarrow as pa
    import pyarrow.csv as pa_csv

    tmp = path.with_name(f".{path.name}.tmp")
    try:
        pa_csv.write_csv(pa.table(columns), tmp)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
