"""``legsim tune`` end to end: the campaign folder, the trials on the backend with a progress bar,
best.toml (the best feasible trial's resolved config, a runnable scenario) and the report."""

from pathlib import Path

import typer

from legsim.app.plots import campaign as plots
from legsim.app.campaign import store
from legsim.app.campaign.backend import Backend, runner
from legsim.app.campaign.finish import finish
from legsim.app.campaign.run import progress_bar
from legsim.app.campaign.spec import resolve
from legsim.app.campaign.tune import feasible_value, pareto_front, trial_overrides, tune
from legsim.core.config.io import to_toml

BEST = "best.toml"
SECOND_METRIC = {"energy_J": "joint_rmse_rad"}  # the Pareto plot's second axis; energy_J otherwise


def run_tuning(out: Path, name: str, spec: dict, params: list, trials: int, seed: int, backend: Backend) -> Path:
    """Run the study; returns the campaign folder (results, best.toml, report.md, plots)."""
    folder = store.create(out, f"tune-{name}", spec)
    typer.echo(f"campaign folder {folder} ({trials} trials)", err=True)
    metric, direction, base = spec["objective"], spec["direction"], spec["base"]
    batch_size = backend.workers if backend.ray is None else max(backend.workers, 2)
    warm = {"index": -1, "overrides": {}, "seed": seed, "config_hash": "warm-up"}
    with progress_bar(trials, 0, quiet=False) as progress, runner(backend, base, spec["time_limit_s"], warm) as pool:
        def run_batch(tasks: list[dict]) -> list[dict]:
            done: list[dict] = []
            pool.run(tasks, lambda row: (store.write_row(folder, row), done.append(row)), progress.start)
            return done

        rows, best = tune(base, params, metric, direction, trials, seed, batch_size, run_batch, progress.count)
    store.compact(folder, rows)
    spec["report"] = tune_section(folder, rows, best, params, metric, direction)
    if best is not None:
        _save_best(folder / BEST, base, best, params, metric)
        typer.echo(f"best: trial {best['trial']}, {metric} = {best[metric]:.6g}, "
                   + ", ".join(f"{k} = {best[k]:.6g}" if isinstance(best[k], float) else f"{k} = {best[k]}"
                               for k, _, _ in params) + f" -> {folder / BEST}", err=True)
    else:
        typer.echo("no feasible trial: every trial fell or failed; no best.toml written", err=True)
    finish(folder, spec | {"tasks": rows}, rows)
    return folder


def _save_best(path: Path, base: dict, best: dict, params: list, metric: str) -> None:
    overrides = trial_overrides(base, {key: best[key] for key, _, _ in params}, best["seed"])
    cfg = resolve(base, {"overrides": overrides, "seed": best["seed"]})
    header = (f"# legsim tune: best feasible trial {best['trial']}, {metric} = {best[metric]!r}\n"
              f"# run it with: legsim run {path.name}\n")
    path.write_text(header + to_toml(cfg), encoding="utf-8")


def tune_section(folder: Path, rows: list[dict], best: dict | None, params: list, metric: str,
                 direction: str) -> list[str]:
    """The best trial against trial 0 (the scenario's own values, when inside the ranges), the
    objective per trial and the Pareto front plot."""
    keys = [key for key, _, _ in params]
    lines = [f"## Tuning: {direction} {metric}, must not fall", "",
             f"{sum(feasible_value(r, metric) is not None for r in rows)} of {len(rows)} trials feasible.", "",
             "| trial | " + " | ".join(keys) + f" | status | {metric} |", "|---|" + "---|" * (len(keys) + 2)]
    for label, row in (("0 (first)", rows[0]), (f"{best['trial']} (best)" if best else "best", best)):
        if row is not None:
            cells = [_fmt(row.get(k)) for k in keys] + [row["status"], _fmt(row.get(metric))]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines.append("")
    if best is not None:
        lines += [f"Best config: [{BEST}]({BEST}) (`legsim run {BEST}` reproduces it).", ""]
    second = SECOND_METRIC.get(metric, "energy_J")
    sign = 1.0 if direction == "minimize" else -1.0
    points = [(feasible_value(r, metric), float(r[second])) for r in rows
              if feasible_value(r, metric) is not None and isinstance(r.get(second), (int, float))]
    front = [(sign * a, b) for a, b in pareto_front([(sign * a, b) for a, b in points])]
    values = [r.get(metric) if isinstance(r.get(metric), (int, float)) else None for r in rows]
    plots.tuning(folder / "plots" / "tuning.png", values, [feasible_value(r, metric) is not None for r in rows],
                 front, points, (metric, second))
    return lines + ["![objective per trial and Pareto front](plots/tuning.png)", ""]


def _fmt(value) -> str:
    return "—" if value is None else f"{value:.6g}" if isinstance(value, float) else str(value)
