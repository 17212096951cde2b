"""``legsim study fopid-vs-pid``: seed 001's FOPID-versus-PID claims measured on the biped.

1. hip step (biped held in the air): the FOPID tuned for ``pm_deg`` at the configured PID's crossover
   on L_hip_pitch (analyze joint --robot biped --joint hip --tune-pm 65) beside the integer PID of the
   same crossover and phase margin (λ = μ = 1, same structure): overshoot, 2 % settling, phase margin;
2. the walk (`biped`, ``duration_s``) over ``seeds`` seeds, every joint on the same gains, for two
   pairs: the PM-65° pair of (1), and the walking pair: the scenario's FOPID (kp 80, kd 1, μ 0.85)
   beside the integer PID of the same crossover and phase margin on the hip model; joint RMSE, mean
   ZMP margin, ZMP inside, peak torque, falls, distance;
3. robustness of the walking pair, seed 0: ground stiffness ×5 (contact.stiffness) and thigh
   inertia ±30 %;
4. memory length of the walking FOPID, seed 0: Grünwald-Letnikov N = 20, 100, 500 and Oustaloup:
   tracking and the controller's cost per control step (12 joints, timed here on this machine).
"""

import time

import numpy as np

from legsim.analysis.joint_analysis import joint_analysis
from legsim.app.scenarios import load_config
from legsim.sim.loop import run

SEED_CLAIMS = {"pid": {"overshoot_pct": 32.0, "settling_time_s": 0.48}, "fopid": {"overshoot_pct": 9.0, "settling_time_s": 0.21}}
ROBUSTNESS = (("ground stiffness x5", ["contact.stiffness=600000.0"]), ("thigh inertia x0.7", ["biped.thigh_inertia_scale=0.7"]),
              ("thigh inertia x1.3", ["biped.thigh_inertia_scale=1.3"]))
MEMORIES = (("GL N=20", ["control.fopid.memory=20"]), ("GL N=100", ["control.fopid.memory=100"]),
            ("GL N=500", ["control.fopid.memory=500"]), ("Oustaloup", ["control.fopid.method=\"oustaloup\""]))
STEP_KEYS = ("overshoot_pct", "settling_time_s", "phase_margin_deg", "crossover_hz", "peak_torque_nm")
COST_CALLS = 2000


def study(seeds: int, duration_s: float, pm_deg: float = 65.0, progress=None) -> dict:
    """The four sections above as a JSON-ready dict; progress(text) is told what runs."""
    say = progress or (lambda text: None)
    say("hip step analysis")
    _, cfg = load_config("biped", [], None, None)
    report = joint_analysis(cfg, "fopid", "hip", pm_deg, 0.2).report
    t = report["tuning"]
    controllers = {
        "fopid": [f"control.fopid.kp={t['kp']}", f"control.fopid.kd={t['kd']}", f"control.fopid.mu={t['mu']}",
                  f"control.fopid.lam={t['lam']}"],
        "pid": [f"control.fopid.kp={report['pid_same_bandwidth']['kp']}", f"control.fopid.kd={report['pid_same_bandwidth']['kd']}",
                "control.fopid.mu=1.0", "control.fopid.lam=1.0"],
    }
    walking = _walking_pair(cfg)
    out = {"tuning": t, "walking_pair": walking, "hip_step": {
        "fopid": {k: report["fopid"][k] for k in STEP_KEYS}, "pid": {k: report["pid_same_bandwidth"][k] for k in STEP_KEYS},
        "seed_001_claims": SEED_CLAIMS}}
    pairs = {"PM 65°": controllers, "walking": {"fopid": [], "pid": walking["set"]}}
    out["walk"] = {f"{pair}, {name}": _walks(sets, range(seeds), duration_s, say, f"{pair} {name}")
                   for pair, sets_of in pairs.items() for name, sets in sets_of.items()}
    out["robustness"] = {label: {name: _walks(sets + extra, [0], duration_s, say, f"{name}, {label}")
                                 for name, sets in pairs["walking"].items()} for label, extra in ROBUSTNESS}
    out["memory"] = {label: _walks(extra, [0], duration_s, say, label)
                     | {"cost_us_per_step": _cost_us(extra)} for label, extra in MEMORIES}
    out["seeds"], out["duration_s"] = seeds, duration_s
    return out


def _walking_pair(cfg) -> dict:
    """The scenario's FOPID on the hip model (its phase margin and crossover) and the integer PID
    (λ = μ = 1) of the same crossover and phase margin, as --set overrides for every joint."""
    from legsim.analysis.fopid_tuning import integer_order_pid
    from legsim.analysis.joint_loop import build_joint_loop, joint_index
    from legsim.sim.controllers import make_controller
    from legsim.sim.rig import assemble

    report = joint_analysis(cfg, "fopid", "hip").report
    pm, crossover_hz = report["phase_margin_deg"], report["crossover_hz"]
    model = assemble(cfg).joint_model
    joint = joint_index("hip", model.layout)
    loop = build_joint_loop(cfg, model, make_controller(cfg, model, "fopid"), joint)
    _, kp, kd = integer_order_pid(cfg, model, loop, pm, 2 * np.pi * crossover_hz)
    return {"phase_margin_deg": pm, "crossover_hz": crossover_hz, "fopid_overshoot_pct": report["overshoot_pct"],
            "pid_kp": kp, "pid_kd": kd,
            "set": [f"control.fopid.kp={kp}", f"control.fopid.kd={kd}", "control.fopid.mu=1.0", "control.fopid.lam=1.0"]}


def _walks(sets: list[str], seeds, duration_s: float, say, label: str) -> dict:
    """Mean metrics of the biped walk over seeds; falls counted."""
    rows = []
    for seed in seeds:
        say(f"walk {label}, seed {seed}")
        _, cfg = load_config("biped", sets, seed, duration_s)
        s = run(cfg, np.random.default_rng(seed)).summary
        rows.append((s["status"] == "fell", s.get("joint_rmse_rad", np.nan), s.get("zmp_margin_mean_m", np.nan),
                     s.get("peak_torque_cmd_Nm", np.nan), s.get("distance_m", np.nan), s.get("zmp_inside_fraction", np.nan)))
    falls, rmse, margin, peak, distance, inside = (np.array(c, dtype=float) for c in zip(*rows))
    return {"runs": len(rows), "falls": int(falls.sum()), "joint_rmse_rad": float(rmse.mean()),
            "zmp_margin_mean_m": float(margin.mean()), "peak_torque_nm": float(peak.max()),
            "distance_m": float(distance.mean()), "zmp_inside_fraction": float(inside.mean())}


def _cost_us(sets: list[str]) -> float:
    """Wall time of one controller step on 12 joints [µs], fastest of 5 batches of COST_CALLS."""
    from legsim.control.base import JointFeedback, JointReference
    from legsim.sim.controllers import make_controller
    from legsim.sim.rig import assemble

    _, cfg = load_config("biped", sets, None, 1.0)
    controller = make_controller(cfg, assemble(cfg).joint_model, "fopid")  # the FOPID alone, no safety monitor
    ref, fb, ff = JointReference.zeros(12), JointFeedback.zeros(12), np.zeros(12)
    rng = np.random.default_rng(0)
    batches = []
    for _ in range(5):
        q = rng.normal(0.0, 0.01, (COST_CALLS, 12))
        start = time.perf_counter()
        for row in q:
            fb.q[:] = row
            controller.step(ref, fb, ff)
        batches.append((time.perf_counter() - start) / COST_CALLS * 1e6)
    return float(np.min(batches))


def table_rows(result: dict) -> list[list[str]]:
    """(section, case, metric columns...) rows of the printed table (docs/biped.md)."""
    rows = []
    for name in ("pid", "fopid"):
        h = result["hip_step"][name]
        claim = SEED_CLAIMS[name]
        rows.append(["hip step", name, f"{h['overshoot_pct']:.1f} % (seed {claim['overshoot_pct']:g} %)",
                     f"{1e3 * h['settling_time_s']:.0f} ms (seed {1e3 * claim['settling_time_s']:.0f} ms)",
                     f"PM {h['phase_margin_deg']:.1f}°, {h['crossover_hz']:.1f} Hz", "", ""])
    for name, w in result["walk"].items():
        pair, controller = name.split(", ")
        rows.append([f"walk, {pair} pair, {w['runs']} seeds", controller, *_walk_cells(w)])
    for label, pair in result["robustness"].items():
        for name, w in pair.items():
            rows.append([f"{label} (walking pair)", name, *_walk_cells(w)])
    for label, w in result["memory"].items():
        rows.append(["memory", label, *_walk_cells(w)[:4], f"{w['cost_us_per_step']:.1f} µs/step"])
    return rows


HEADER = ["case", "controller", "joint RMSE / overshoot", "ZMP margin / settling", "peak torque / margins", "falls",
          "distance"]


def _walk_cells(w: dict) -> list[str]:
    return [f"{1e3 * w['joint_rmse_rad']:.2f} mrad", f"{1e3 * w['zmp_margin_mean_m']:.1f} mm (in {100 * w['zmp_inside_fraction']:.1f} %)",
            f"{w['peak_torque_nm']:.2f} N·m", f"{w['falls']}/{w['runs']}", f"{w['distance_m']:.2f} m"]


def markdown_table(result: dict) -> str:
    """The table of :func:`table_rows` as GitHub markdown (study.md, docs/biped.md's table)."""
    lines = ["| " + " | ".join(HEADER) + " |", "|" + " --- |" * len(HEADER)]
    lines += ["| " + " | ".join(cell.replace("|", "/") for cell in row) + " |" for row in table_rows(result)]
    return "\n".join(lines) + "\n"
