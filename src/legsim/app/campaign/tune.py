"""Gain tuning with Optuna: seeded TPE over ``--param`` ranges, one summary metric as the
objective, "must not fall" as a constraint, runs in parallel batches on the campaign backend.

    --param control.pid.kp=40:200        uniform float in [40, 200]
    --param control.pid.kd=0.5:10:log    log-uniform
    --param control.joint="pid","smc"    categorical
    --param control.pid.kd.knee=0.2:3    one joint kind's element of a per-kind value (.abad, .hip,
                                         .knee); the other kinds keep the scenario's values

Each batch asks the study for ``workers`` trials, runs them (an already-run config is not run
again), and tells the results in trial order, so a tuning run is reproducible for a given seed
and worker count. A trial is feasible when its run ended ``ok`` (did not fall, did not fail);
a trial whose objective is undefined (e.g. cost of transport of a robot that did not move) or
whose run failed is told as failed. The best feasible trial's config is saved as best.toml, a
scenario ``legsim run`` takes as it is.
"""

import optuna

from legsim.app.campaign.spec import config_hash, finite_number, resolve, split_option
from legsim.core.config.io import toml_value
from legsim.core.errors import LegsimInputError
from legsim.core.layout import JOINT_KINDS

MINIMIZE = ("cost_of_transport", "energy_J", "joint_rmse_rad", "roll_rms_deg", "pitch_rms_deg", "roll_max_deg",
            "pitch_max_deg", "foot_slip_m", "torque_variation_Nm_per_s", "peak_torque_cmd_Nm",
            "voltage_saturation_frac", "torque_saturation_frac")
MAXIMIZE = ("distance_m", "displacement_m", "mean_speed_mps")
ALIASES = {"cot": "cost_of_transport", "energy": "energy_J", "rmse": "joint_rmse_rad", "speed": "mean_speed_mps",
           "distance": "distance_m"}


def parse_objective(name: str) -> tuple[str, str]:
    """(summary metric, "minimize" | "maximize") of an objective name or alias."""
    metric = ALIASES.get(name, name)
    if metric in MINIMIZE:
        return metric, "minimize"
    if metric in MAXIMIZE:
        return metric, "maximize"
    names = ", ".join([*ALIASES, *MINIMIZE, *MAXIMIZE])
    raise LegsimInputError(f"--objective {name!r}: unknown; choose one of {names}")


def parse_param(option: str) -> tuple[str, str, list]:
    """``key=lo:hi`` (float), ``key=lo:hi:log`` or ``key=a,b,...`` -> (key, kind, args)."""
    key, text = split_option(option, "--param")
    if ":" not in text:
        choices = [toml_value(v, f"--param {key}") for v in text.split(",")]
        if len(choices) < 2:
            raise LegsimInputError(f"--param {option!r}: a categorical parameter needs at least two values")
        return key, "categorical", choices
    parts = text.split(":")
    log = len(parts) == 3 and parts[2].strip() == "log"
    bounds = [toml_value(p, f"--param {key}") for p in parts[:2]]
    numbers = all(finite_number(b) for b in bounds)
    if len(parts) not in (2, 3) or (len(parts) == 3 and not log) or not numbers or not bounds[0] < bounds[1]:
        raise LegsimInputError(
            f"--param {option!r}: expected key=LOW:HIGH (finite, LOW < HIGH), key=LOW:HIGH:log or key=A,B")
    if log and bounds[0] <= 0:
        raise LegsimInputError(f"--param {option!r}: a log range needs LOW > 0")
    return key, "log" if log else "float", [float(b) for b in bounds]


def suggest(trial: optuna.Trial, params: list[tuple[str, str, list]]) -> dict:
    """The trial's overrides: one value per parameter."""
    values = {}
    for key, kind, args in params:
        if kind == "categorical":
            values[key] = trial.suggest_categorical(key, args)
        else:
            values[key] = trial.suggest_float(key, args[0], args[1], log=kind == "log")
    return values


def make_study(direction: str, seed: int) -> optuna.Study:
    """An in-memory study with TPE seeded by ``seed`` (it reads each trial's constraint); TPE
    takes 32-bit seeds, so a larger sim.seed is taken modulo 2^32."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.create_study(direction=direction, sampler=optuna.samplers.TPESampler(seed=seed % 2**32))


def scenario_values(base: dict, params: list[tuple[str, str, list]], seed: int) -> dict:
    """The scenario's own values of the tuned keys, where each is a scalar inside its range
    (trial 0 then runs the scenario as given: the baseline)."""
    cfg, values = resolve(base, {"overrides": {}, "seed": seed}), {}
    for key, kind, args in params:
        value = _value_at(cfg, key)
        if kind == "categorical":
            inside = value in args
        else:
            inside = isinstance(value, (int, float)) and not isinstance(value, bool) and args[0] <= value <= args[1]
        if inside:
            values[key] = value
    return values


def trial_overrides(base: dict, values: dict, seed: int) -> dict:
    """A trial's parameter values as config overrides: ``KEY.abad|hip|knee`` values become one
    (abad, hip, knee) list for KEY, the kinds not tuned keeping the scenario's values."""
    overrides: dict = {}
    for key, value in values.items():
        field, kind = _split_kind(key)
        if kind is None:
            overrides[key] = value
            continue
        if field not in overrides:
            current = _value_at(resolve(base, {"overrides": {}, "seed": seed}), field)
            overrides[field] = list(current) if isinstance(current, tuple) else [current] * len(JOINT_KINDS)
        overrides[field][kind] = value
    return overrides


def _split_kind(key: str) -> tuple[str, int | None]:
    """("control.pid.kp", 2) for "control.pid.kp.knee"; (key, None) for a key without a kind."""
    head, _, last = key.rpartition(".")
    return (head, JOINT_KINDS.index(last)) if head and last in JOINT_KINDS else (key, None)


def _value_at(cfg, key: str):
    """The resolved value of a dotted key (an element of a per-kind value for KEY.kind); None if absent."""
    field, kind = _split_kind(key)
    value = cfg
    for part in field.split("."):
        value = getattr(value, part, None)
    if kind is None:
        return value
    return value[kind] if isinstance(value, tuple) else value


def tune(base: dict, params: list, metric: str, direction: str, trials: int, seed: int, batch_size: int,
         run_batch, on_trial=lambda row: None) -> tuple[list[dict], dict | None]:
    """Run ``trials`` trials; ``run_batch(tasks) -> rows``; ``on_trial(row)`` after each is told.
    Trial 0 is the scenario's own values when they are all inside the ranges.
    Returns (rows in trial order, the best feasible row or None)."""
    study, seen, rows = make_study(direction, seed), {}, []
    own = scenario_values(base, params, seed)
    if len(own) == len(params):
        study.enqueue_trial(own)
    while len(rows) < trials:
        asked = [study.ask() for _ in range(min(batch_size, trials - len(rows)))]
        suggested = [suggest(t, params) for t in asked]
        tasks = [_task(base, len(rows) + i, trial_overrides(base, v, seed), seed) for i, v in enumerate(suggested)]
        fresh = {t["config_hash"]: t for t in tasks if t["config_hash"] not in seen}
        seen |= {r["config_hash"]: r for r in run_batch(list(fresh.values()))}
        for trial, task, values in zip(asked, tasks, suggested):
            row = dict(seen[task["config_hash"]], run=task["index"], trial=trial.number) | values
            _tell(study, trial, row, metric)
            rows.append(row)
            on_trial(row)
    feasible = [r for r in rows if feasible_value(r, metric) is not None]
    pick = min if direction == "minimize" else max
    return rows, pick(feasible, key=lambda r: r[metric]) if feasible else None


def feasible_value(row: dict, metric: str) -> float | None:
    """The objective of a feasible trial (ran to the end, did not fall), else None."""
    value = row.get(metric)
    return float(value) if row["status"] == "ok" and isinstance(value, (int, float)) else None


def pareto_front(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The points no other point beats in both coordinates (both minimised)."""
    return [p for p in points if not any(q[0] <= p[0] and q[1] <= p[1] and q != p for q in points)]


def _task(base: dict, index: int, overrides: dict, seed: int) -> dict:
    task = {"index": index, "overrides": overrides, "seed": seed}
    task["config_hash"] = config_hash(resolve(base, task))
    return task


def _tell(study: optuna.Study, trial: optuna.Trial, row: dict, metric: str) -> None:
    value = row.get(metric)
    trial.set_constraint("fell_or_failed", -1.0 if row["status"] == "ok" else 1.0)  # feasible when <= 0
    if row["status"] in ("error", "diverged") or not isinstance(value, (int, float)):
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
    else:
        study.tell(trial, float(value))
