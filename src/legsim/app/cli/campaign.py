"""``legsim sweep``: parameter sweeps and Monte Carlo campaigns, local or on Ray, resumable.

Every spec error (unknown key, empty range, bad distribution, a config a run would reject) is
found before any run starts and raised as a LegsimInputError (cli.main: one line, exit 2). The
campaign folder's path is the last line printed; the exit code is 0 once every run is stored
(failed runs are results too)."""

from pathlib import Path
from typing import Annotated, NamedTuple, Optional

import typer

from legsim.app.campaign.spec import MAX_RUNS
from legsim.app.cli.options import (
    DurationOpt,
    PackagePathOpt,
    RobotOpt,
    ScenarioArg,
    SeedOpt,
    SetOpt,
    check_out_dir,
    parse_number,
    parse_seed_duration,
    robot_sets,
)
from legsim.app.scenarios import build_robot_config, read_scenario
from legsim.core.config import Config
from legsim.core.config.base import seed_range
from legsim.core.errors import LegsimInputError
from legsim.core.layout import layout_of

DEFAULT_TIME_LIMIT_S = 600.0
MAX_WORKERS_PER_CORE = 4  # more worker processes than this per core only share the cores (and the memory)
WorkersOpt = Annotated[Optional[str], typer.Option(metavar="N", help="Local worker processes (default: all cores).")]
RayOpt = Annotated[Optional[str], typer.Option(
    "--ray", metavar="ADDRESS", help="Run on a Ray cluster: host:port, auto (a running one) or local.")]
TimeLimitOpt = Annotated[Optional[str], typer.Option(
    metavar="S", help=f"Per-run wall-clock limit, s (default {DEFAULT_TIME_LIMIT_S:g}); longer runs are failed.")]
CampaignOutOpt = Annotated[Path, typer.Option(help="Folder that receives the campaign folder.")]


def sweep_command(
    scenario: ScenarioArg = "default",
    grid: Annotated[Optional[list[str]], typer.Option(
        "--grid", metavar="KEY=A:B:STEP|A,B,C", help="A grid axis, e.g. control.pid.kp=60:140:20.")] = None,
    random: Annotated[Optional[str], typer.Option(
        "--random", metavar="N", help="Monte Carlo samples of the --dist keys.")] = None,
    dist: Annotated[Optional[list[str]], typer.Option(
        "--dist", metavar="KEY=NAME(ARGS)", help="A sampled key, e.g. 'contact.mu_static=uniform(0.6,1.4)'.")] = None,
    seeds: Annotated[str, typer.Option(metavar="N", help="Seeds per parameter point (sim.seed, +1, ...).")] = "1",
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    sets: SetOpt = None,
    seed: SeedOpt = None,
    duration: DurationOpt = None,
    time_limit: TimeLimitOpt = None,
    out: CampaignOutOpt = Path("runs"),
    resume: Annotated[Optional[Path], typer.Option(
        metavar="DIR", help="Finish the runs of this campaign folder that are not stored yet.")] = None,
    robot: RobotOpt = None,
    package_path: PackagePathOpt = None,
) -> int:
    """Run a grid (--grid) and/or Monte Carlo (--random N --dist) sweep × seeds; write a campaign folder."""
    backend = _backend(workers, ray)
    if resume is not None:
        if grid or dist or random or sets or seed or duration or time_limit or robot or package_path:
            raise LegsimInputError("--resume DIR takes the campaign from DIR/spec.json: give no other spec options")
        return resume_campaign(resume, backend)
    from legsim.app.campaign.spec import make_tasks, sweep_overrides

    n_seeds, n_random = _count("--seeds", seeds), None if random is None else _count("--random", random)
    name, sets, base, _, base_seed, _ = _base(scenario, sets, seed, duration, robot, package_path)
    overrides = sweep_overrides(grid or [], dist or [], n_random, base_seed)
    tasks = make_tasks(base, overrides, seed_range(base_seed, n_seeds))
    keys = list(overrides[0])
    options = {"grid": grid or [], "random": n_random, "dist": dist or [], "seeds": n_seeds, "set": sets,
               "duration": duration}
    spec = _spec("sweep", name, base, tasks, time_limit, options, keys=keys)
    return start_campaign(out, f"sweep-{name}", spec, backend)


def start_campaign(out: Path, name: str, spec: dict, backend) -> int:
    """Create the campaign folder for a validated spec and run it."""
    check_out_dir(out)
    from legsim.app.campaign import store

    folder = store.create(out, name, spec)
    typer.echo(f"campaign folder {folder} ({len(spec['tasks'])} runs)", err=True)
    return _run(folder, spec, backend)


def resume_campaign(folder: Path, backend) -> int:
    """Run the tasks of ``folder``'s spec that are not stored yet, then rewrite its results."""
    from legsim.app.campaign import store
    from legsim.app.campaign.spec import check_spec

    spec = store.read_spec(folder)
    check_spec(spec, f"--resume {str(folder)!r}: {store.SPEC}")
    if spec.get("kind") == "tune":
        raise LegsimInputError(f"--resume {str(folder)!r}: a tune campaign cannot be resumed; start it again")
    return _run(folder, spec, backend)


def _run(folder: Path, spec: dict, backend) -> int:
    from legsim.app.campaign.finish import finish
    from legsim.app.campaign.run import execute

    rows = execute(folder, spec, backend)
    finish(folder, spec, rows)
    typer.echo(str(folder))
    return 0


class CampaignBase(NamedTuple):
    """What every run of a campaign starts from: the scenario's name, the --set overrides (the
    robot's first), the validated base table and its Config, its resolved sim.duration_s [s] and
    the base seed."""

    name: str
    sets: list[str]
    table: dict
    duration_s: float
    seed: int
    cfg: Config


def _base(scenario: str, sets: list[str] | None, seed: str | None, duration: str | None, robot: str | None,
          package_path: list[str] | None) -> CampaignBase:
    """The campaign's CampaignBase from the run options shared by sweep, faults and tune."""
    from legsim.app.campaign.spec import base_table

    seed_n, duration_s = parse_seed_duration(seed, duration)
    sets = [*robot_sets(robot, package_path), *(sets or [])]
    name, raw = read_scenario(scenario)
    table = base_table(raw, sets, duration_s)
    cfg = build_robot_config(table)
    first_seed = cfg.sim.seed if seed_n is None else seed_range(seed_n, 1)[0]
    return CampaignBase(name, sets, table, cfg.sim.duration_s, first_seed, cfg)


def _spec(kind: str, name: str, base: dict, tasks: list[dict], time_limit: str | None, options: dict, **extra) -> dict:
    limit = parse_number("--time-limit", time_limit, float)
    if limit is not None and not 0 < limit < float("inf"):
        raise LegsimInputError(f"--time-limit {time_limit!r}: expected a finite number of seconds > 0")
    return {"kind": kind, "scenario": name, "base": base, "time_limit_s": limit or DEFAULT_TIME_LIMIT_S,
            "options": options, "tasks": tasks, **extra}


def _backend(workers: str | None, ray: str | None):
    from legsim.app.campaign.backend import Backend, default_workers

    most = MAX_WORKERS_PER_CORE * default_workers() if ray is None else MAX_RUNS  # a cluster has other cores
    n = default_workers() if workers is None else _count("--workers", workers, most)
    if ray is not None and not ray.strip():
        raise LegsimInputError("--ray '': expected host:port, auto or local")
    return Backend(n, ray)


def _count(option: str, text: str, most: int = MAX_RUNS) -> int:
    """``text`` as a whole number in 1 .. ``most`` (default: a campaign's most runs)."""
    n = parse_number(option, text, int)
    if not 1 <= n <= most:
        raise LegsimInputError(f"{option} {text!r}: expected a whole number in 1 .. {most}")
    return n


campaign_app = typer.Typer(add_completion=False, help="Fault-injection campaigns (resume with legsim sweep --resume).")


@campaign_app.command("faults")
def faults_command(
    scenario: ScenarioArg = "default",
    seeds: Annotated[str, typer.Option(metavar="N", help="Runs (seeds) per fault kind.")] = "20",
    kinds: Annotated[Optional[str], typer.Option(
        metavar="A,B,...", help="Fault kinds to inject (default: all), e.g. push,leg_failure.")] = None,
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    sets: SetOpt = None,
    seed: SeedOpt = None,
    duration: DurationOpt = None,
    time_limit: TimeLimitOpt = None,
    out: CampaignOutOpt = Path("runs"),
    robot: RobotOpt = None,
    package_path: PackagePathOpt = None,
) -> int:
    """Inject one random fault per run (each kind × N seeds); report survival per fault (Wilson 95 %)."""
    from legsim.app.campaign.faults import fault_lists, parse_kinds
    from legsim.app.campaign.spec import make_tasks

    backend = _backend(workers, ray)
    n_seeds = _count("--seeds", seeds)
    name, sets, base, duration_s, base_seed, cfg = _base(scenario, sets, seed, duration, robot, package_path)
    fault_kinds = parse_kinds(kinds, cfg=cfg)
    seed_list = seed_range(base_seed, n_seeds)
    faults = fault_lists(fault_kinds, seed_list, duration_s, base_seed, layout_of(cfg.robot.source))
    tasks = make_tasks(base, [{} for _ in fault_kinds], seed_list, faults)
    options = {"seeds": n_seeds, "kinds": fault_kinds, "set": sets, "duration": duration}
    return start_campaign(out, f"faults-{name}", _spec("faults", name, base, tasks, time_limit, options), backend)


@campaign_app.command("matrix")
def matrix_command(
    controllers: Annotated[str, typer.Option(
        metavar="A,B,...", help="Joint controllers, e.g. pid,smc,fopid.")] = "pid,smc,fopid",
    scenarios: Annotated[str, typer.Option(
        metavar="A,B,...", help="Scenarios (built-in names or .toml paths), e.g. default,rough,slope.")] = "default",
    faults: Annotated[str, typer.Option(
        metavar="A,B,...", help="Fault kinds, e.g. push,can_loss,imu_failure.")] = "push,can_loss,imu_failure",
    seeds: Annotated[str, typer.Option(metavar="N", help="Runs (seeds) per cell.")] = "20",
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    sets: SetOpt = None,
    seed: SeedOpt = None,
    duration: DurationOpt = None,
    time_limit: TimeLimitOpt = None,
    out: CampaignOutOpt = Path("runs"),
    robot: RobotOpt = None,
    package_path: PackagePathOpt = None,
) -> int:
    """Cross controllers × scenarios × fault kinds × N seeds (one random fault per run); report
    survival per cell with Wilson 95 % intervals and the worst cell."""
    from legsim.app.campaign.faults import parse_kinds
    from legsim.app.campaign.matrix import matrix_tasks, parse_names
    from legsim.app.studies.compare import parse_controllers

    backend = _backend(workers, ray)
    names, kinds = parse_controllers(controllers), parse_kinds(faults, "--faults")
    n_seeds, scenario_names = _count("--seeds", seeds), parse_names("--scenarios", scenarios)
    bases = []
    for scenario in scenario_names:
        try:
            bases.append(_base(scenario, sets, seed, duration, robot, package_path))
            parse_kinds(faults, "--faults", bases[-1].cfg)  # each kind must act on each scenario's robot
        except LegsimInputError as err:
            raise LegsimInputError(f"--scenarios {scenario}: {err}") from None
    if len({b.name for b in bases}) < len(bases):
        raise LegsimInputError(f"--scenarios {scenarios!r}: two scenarios have the same name (file stem)")
    tasks = matrix_tasks(bases, names, kinds, n_seeds)
    options = {"controllers": names, "scenarios": [b.name for b in bases], "faults": kinds, "seeds": n_seeds,
               "set": bases[0].sets, "duration": duration}
    spec = _spec("matrix", ",".join(options["scenarios"]), {}, tasks, time_limit, options)
    return start_campaign(out, "matrix", spec, backend)


def tune_command(
    scenario: ScenarioArg = "default",
    param: Annotated[Optional[list[str]], typer.Option(
        "--param", metavar="KEY=LOW:HIGH[:log]|A,B", help="A tuned key, e.g. control.pid.kp=40:200.")] = None,
    objective: Annotated[str, typer.Option(help="Summary metric to optimise, e.g. cot, joint_rmse_rad, distance_m.")] = "cot",
    trials: Annotated[str, typer.Option(metavar="N", help="Number of trials.")] = "50",
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    sets: SetOpt = None,
    seed: SeedOpt = None,
    duration: DurationOpt = None,
    time_limit: TimeLimitOpt = None,
    out: CampaignOutOpt = Path("runs"),
    robot: RobotOpt = None,
    package_path: PackagePathOpt = None,
) -> int:
    """Tune keys with Optuna (seeded TPE, must not fall); print and save the best config as best.toml."""
    from legsim.app.campaign.tune import parse_objective, parse_param

    backend = _backend(workers, ray)
    metric, direction = parse_objective(objective)
    if not param:
        raise LegsimInputError("legsim tune needs at least one --param KEY=LOW:HIGH, e.g. control.pid.kp=40:200")
    params, n_trials = [parse_param(p) for p in param], _count("--trials", trials)
    name, sets, base, _, base_seed, _ = _base(scenario, sets, seed, duration, robot, package_path)
    _check_params(base, params, base_seed)
    options = {"param": param, "objective": metric, "trials": n_trials, "set": sets, "duration": duration}
    spec = _spec("tune", name, base, [], time_limit, options, objective=metric, direction=direction)
    check_out_dir(out)
    from legsim.app.campaign.tune_run import run_tuning

    folder = run_tuning(out, name, spec, params, n_trials, base_seed, backend)
    typer.echo(str(folder))
    return 0


def _check_params(base: dict, params: list, seed: int) -> None:
    """Each range's ends (each choice) must give a valid config: say which before any run."""
    from legsim.app.campaign.spec import resolve
    from legsim.app.campaign.tune import trial_overrides

    for key, kind, args in params:
        for value in args:
            try:
                resolve(base, {"overrides": trial_overrides(base, {key: value}, seed), "seed": seed})
            except LegsimInputError as err:
                raise LegsimInputError(f"--param {key}={value!r}: {err}") from None
