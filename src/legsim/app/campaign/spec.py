"""Campaign specs: the parameter values of every run of a sweep, from ``--grid`` and ``--dist``.

    --grid control.pid.kp=60:140:20      60, 80, ..., 140 (start:stop:step, stop included)
    --grid terrain.slope_deg=0,5,10      a list of values (TOML values: numbers, "strings", true)
    --dist contact.mu_static=uniform(0.6,1.4)   with --random N: N Monte Carlo samples
           (uniform(a,b), loguniform(a,b), normal(mean,std), randint(a,b) inclusive, choice(a,b,...))

A sweep's runs are the Cartesian product grid × samples × seeds. Every run is a JSON-able task
``{"index", "overrides", "seed", "faults"?, "base"?, "config_hash"}``; its config is the base
scenario table (scenario <- --set <- --duration; the task's own ``base`` in a matrix campaign,
which crosses scenarios) with the task's overrides and seed applied, and its
``config_hash`` (SHA-256 of the resolved config) names its result in the store, so a resumed
campaign skips what it already holds. All configs are validated before any run starts.
"""

import copy
import hashlib
import itertools
import math
import re
from typing import Any

import numpy as np

from legsim.app.scenarios import build_robot_config
from legsim.core.config import Config
from legsim.core.config.io import apply_override, parse_override, toml_value
from legsim.core.errors import LegsimInputError

DISTRIBUTIONS = ("uniform", "loguniform", "normal", "randint", "choice")
MAX_GRID_VALUES = 100_000  # a range with more values than this is a typo, not a sweep
MAX_RUNS = 100_000  # runs of one campaign (each is validated before any starts: ~0.5 ms apiece)


def base_table(raw: dict, sets: list[str], duration_s: float | None) -> dict:
    """The scenario table every run starts from: ``raw`` with the ``--set`` overrides and the duration."""
    table = copy.deepcopy(raw)
    for assignment in sets:
        apply_override(table, *parse_override(assignment))
    if duration_s is not None:
        apply_override(table, "sim.duration_s", duration_s)
    return table


def resolve(base: dict, task: dict) -> Config:
    """The validated Config of one task: base table (the task's own ``base`` where it has one: a
    matrix crosses scenarios) <- overrides <- faults <- seed."""
    table = copy.deepcopy(task.get("base", base))
    for key, value in task["overrides"].items():
        apply_override(table, key, value)
    if task.get("faults") is not None:  # the task's faults replace the scenario's, random ones too
        table["faults"] = task["faults"]
        table.pop("faults_random", None)
    apply_override(table, "sim.seed", task["seed"])
    return build_robot_config(table)


def config_hash(cfg: Config) -> str:
    """SHA-256 (hex, first 16 digits) of the resolved config: equal configs, equal results."""
    return hashlib.sha256(cfg.model_dump_json().encode()).hexdigest()[:16]


def parse_grid(option: str) -> tuple[str, list]:
    """``key=start:stop:step`` or ``key=a,b,c`` -> (key, values); an empty range is an error. A
    colon inside quotes is part of a string value (``robot.source="builtin:small","builtin:large"``)."""
    key, text = split_option(option, "--grid")
    if ":" in text and not any(quote in text for quote in "\"'"):
        values = _range_values(option, text)
    else:
        values = [toml_value(v, f"--grid {key}") for v in text.split(",")]
    if not values or any(v == "" for v in values):
        raise LegsimInputError(f"--grid {option!r}: no values; expected start:stop:step or a,b,c")
    if len(set(map(repr, values))) != len(values):
        raise LegsimInputError(f"--grid {option!r}: a value is repeated (every run must differ)")
    return key, values


def parse_dist(option: str) -> tuple[str, str, list]:
    """``key=name(args)`` -> (key, name, args), checked: e.g. uniform(0.6,1.4) needs low < high."""
    key, text = split_option(option, "--dist")
    match = re.fullmatch(r"(\w+)\((.*)\)", text)
    if match is None or match.group(1) not in DISTRIBUTIONS:
        raise LegsimInputError(
            f"--dist {option!r}: expected key=NAME(ARGS) with NAME one of {', '.join(DISTRIBUTIONS)}, "
            "e.g. contact.mu_static=uniform(0.6,1.4)"
        )
    name, args = match.group(1), [toml_value(a, f"--dist {key}") for a in match.group(2).split(",") if a.strip()]
    _check_dist(option, name, args)
    return key, name, args


def sample(name: str, args: list, rng: np.random.Generator) -> Any:
    """One draw of a distribution checked by parse_dist (plain Python numbers, for JSON)."""
    if name == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if name == "loguniform":
        return float(np.exp(rng.uniform(np.log(args[0]), np.log(args[1]))))
    if name == "normal":
        return float(rng.normal(args[0], args[1]))
    if name == "randint":
        return int(rng.integers(args[0], args[1], endpoint=True))
    return args[int(rng.integers(len(args)))]


def sweep_overrides(grid: list[str], dists: list[str], n_random: int | None, sample_seed: int) -> list[dict]:
    """The override dicts of a sweep: grid product × ``n_random`` samples (one when no --random)."""
    grid_axes = [parse_grid(option) for option in grid]
    dist_axes = [parse_dist(option) for option in dists]
    if dist_axes and n_random is None:
        raise LegsimInputError("--dist needs --random N (the number of Monte Carlo samples)")
    if n_random is not None and (n_random < 1 or not dist_axes):
        raise LegsimInputError("--random N needs N >= 1 and at least one --dist key=NAME(ARGS)")
    keys = [key for key, _ in grid_axes] + [key for key, _, _ in dist_axes]
    if len(set(keys)) != len(keys):
        raise LegsimInputError(f"a key is given twice in --grid/--dist: {', '.join(keys)}")
    check_run_count(math.prod(len(values) for _, values in grid_axes) * (n_random or 1), "parameter points")
    rng = np.random.default_rng(sample_seed)
    samples = [{key: sample(name, args, rng) for key, name, args in dist_axes} for _ in range(n_random or 1)]
    points = itertools.product(*[[(key, v) for v in values] for key, values in grid_axes])
    return [dict(point) | drawn for point in points for drawn in samples]


def make_tasks(base: dict, overrides: list[dict], seeds: list[int], faults: list | None = None) -> list[dict]:
    """Tasks for every (overrides, seed) pair (``faults[i]``: run i's fault list, if given),
    each validated; the first bad config raises LegsimInputError naming its overrides."""
    check_run_count(len(overrides) * len(seeds), "runs")
    tasks = []
    for i, (point, seed) in enumerate(itertools.product(overrides, seeds)):
        task = {"index": i, "overrides": point, "seed": seed}
        if faults is not None:
            task["faults"] = faults[i]
        try:
            task["config_hash"] = config_hash(resolve(base, task))
        except LegsimInputError as err:
            where = ", ".join(f"{k}={v!r}" for k, v in point.items()) or f"seed {seed}"
            raise LegsimInputError(f"run {i} ({where}): {err}") from None
        tasks.append(task)
    return tasks


SPEC_FIELDS = {"kind": str, "scenario": str, "base": dict, "options": dict, "tasks": list, "time_limit_s": (int, float)}
TASK_FIELDS = {"index": int, "overrides": dict, "seed": int, "config_hash": str}


def check_spec(spec: Any, source: str) -> None:
    """A spec read back from a campaign folder (``--resume``) has the fields a campaign needs and
    every task still resolves to a valid config; else LegsimInputError naming ``source``."""
    if not isinstance(spec, dict):
        raise LegsimInputError(f"{source}: expected a JSON object with {', '.join(SPEC_FIELDS)}")
    _check_fields(spec, SPEC_FIELDS, f"{source}: ")
    for i, task in enumerate(spec["tasks"]):
        _check_fields(task, TASK_FIELDS, f"{source}: tasks[{i}].")
    limit = spec["time_limit_s"]
    if not 0 < limit < float("inf"):
        raise LegsimInputError(f"{source}: time_limit_s = {limit}: expected a finite number of seconds > 0")
    check_run_count(len(spec["tasks"]), "runs")
    for task in spec["tasks"]:
        try:
            resolve(spec["base"], task)
        except LegsimInputError as err:
            raise LegsimInputError(f"{source}: run {task['index']}: {err}") from None


def _check_fields(item: Any, fields: dict, where: str) -> None:
    """LegsimInputError naming the first of ``fields`` (name -> type) that ``item`` lacks or holds
    with another type (a bool is not a number)."""
    for name, kind in fields.items():
        value = item.get(name) if isinstance(item, dict) else None
        if not isinstance(value, kind) or isinstance(value, bool):
            raise LegsimInputError(f"{where}{name} is missing or of the wrong type; "
                                   "the file was not written by legsim sweep or was edited")  # fmt: skip


def check_run_count(count: int, what: str) -> None:
    """LegsimInputError when a campaign would hold more than MAX_RUNS runs."""
    if count > MAX_RUNS:
        raise LegsimInputError(f"the campaign has {count} {what}, more than {MAX_RUNS} runs: "
                               "use fewer values, samples or seeds")  # fmt: skip


def split_option(option: str, flag: str) -> tuple[str, str]:
    key, sep, text = option.partition("=")
    key, text = key.strip(), text.strip()
    if not sep or not key or any(not part for part in key.split(".")) or not text:
        raise LegsimInputError(f"{flag} {option!r}: expected dotted.key=VALUES, e.g. control.pid.kp=60:140:20")
    return key, text


def _range_values(option: str, text: str) -> list:
    parts = [toml_value(p, "--grid") for p in text.split(":")]
    if len(parts) != 3 or not all(finite_number(p) for p in parts):
        raise LegsimInputError(f"--grid {option!r}: a range is start:stop:step with three finite numbers")
    start, stop, step = parts
    if step <= 0 or stop < start:
        raise LegsimInputError(f"--grid {option!r}: empty range; needs step > 0 and stop >= start")
    count = np.floor((stop - start) / step + 1e-9) + 1  # a float: the ratio of two finite numbers may be inf
    if count > MAX_GRID_VALUES:
        raise LegsimInputError(f"--grid {option!r}: more than {MAX_GRID_VALUES} values ({count:.3g})")
    count = int(count)
    if all(isinstance(p, int) for p in parts):
        return [start + i * step for i in range(count)]
    return [round(start + i * step, 12) for i in range(count)]


def finite_number(value: Any) -> bool:
    """Whether ``value`` is a finite int or float (not a bool, not an int beyond a float's range)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _check_dist(option: str, name: str, args: list) -> None:
    numbers = all(finite_number(a) for a in args)
    if name == "choice":
        ok, need = len(args) >= 1, "at least one value"
    elif name == "randint":
        ok, need = len(args) == 2 and all(isinstance(a, int) for a in args) and args[0] <= args[1], "whole numbers a <= b"
    elif name == "normal":
        ok, need = len(args) == 2 and numbers and args[1] > 0, "mean and std > 0"
    else:
        low_ok = name == "uniform" or (numbers and len(args) == 2 and args[0] > 0)
        ok, need = len(args) == 2 and numbers and args[0] < args[1] and low_ok, "low < high" + (
            " and low > 0" if name == "loguniform" else "")
    if not ok:
        raise LegsimInputError(f"--dist {option!r}: bad {name} arguments {args}; expected {need}")
