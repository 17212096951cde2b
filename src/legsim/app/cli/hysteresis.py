"""``legsim analyze hysteresis LOOP.csv``: the motor hysteresis (Prandtl–Ishlinskii play weights,
physics/actuation/hysteresis.py) identified from a measured torque-current record (analysis/hysteresis_fit.py),
printed with the ``--set`` options that put it into a run."""

import csv
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from legsim.core.config.actuator import MAX_PLAYS
from legsim.core.errors import LegsimInputError

COLUMNS = ("current_a", "torque_nm")
DEFAULT_PLAYS = 8
DEFAULT_RADIUS_SHARE = 0.1  # default largest radius: this share of the record's largest |current|


def analyze_hysteresis_command(
    loop: Annotated[Path, typer.Argument(help="CSV with a header and the columns current_a [A], torque_nm [N*m].")],
    radii: Annotated[
        Optional[str],
        typer.Option(
            metavar="A,A,...", help="Play radii, increasing, >= 0 (default: 8 evenly from 0 to 0.1 x max |current|)."
        ),
    ] = None,
) -> int:
    """Fit the play weights and the torque constant Kt*N to the record; print them, the fit's
    error and the --set options for a run."""
    current, torque = read_loop(loop)
    radii_a = _radii(radii, float(np.max(np.abs(current))))
    from legsim.analysis.hysteresis_fit import fit_hysteresis

    try:
        fit = fit_hysteresis(current, torque, radii_a)
    except ValueError as err:
        raise LegsimInputError(f"LOOP {str(loop)!r}: {err}") from None
    for r, w in zip(fit.radii_a, fit.weights):
        typer.echo(f"play radius {r:8.4f} A   weight {w:.4f}")
    typer.echo(f"torque constant Kt*N {fit.torque_per_amp:.5g} N*m/A (legsim: motor.kt * robot.gear_ratio)")
    typer.echo(f"fit error over {current.size} samples: rms {fit.rms_error_nm:.3g} N*m, max {fit.max_error_nm:.3g} N*m")
    typer.echo(f"--set 'actuator.hysteresis.radii_a={_toml_list(fit.radii_a)}' "
               f"--set 'actuator.hysteresis.weights={_toml_list(fit.weights)}'")
    return 0


def read_loop(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(current (T,) [A], torque (T,) [N·m]) from a CSV with the header columns COLUMNS; a
    LegsimInputError naming the file and what is wrong otherwise."""
    if not path.is_file():
        raise LegsimInputError(f"LOOP {str(path)!r}: {'a folder' if path.is_dir() else 'file not found'} "
                               f"(expected a CSV with columns {', '.join(COLUMNS)})")
    with path.open(newline="", encoding="utf-8", errors="replace") as f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or ())]
        if missing:
            raise LegsimInputError(f"LOOP {str(path)!r}: no column {', '.join(missing)} in the header "
                                   f"(expected {', '.join(COLUMNS)})")
        rows = [(row[COLUMNS[0]], row[COLUMNS[1]], reader.line_num) for row in reader]
    if len(rows) < 2:
        raise LegsimInputError(f"LOOP {str(path)!r}: {len(rows)} data rows; a loop needs many samples")
    values = np.empty((len(rows), 2))
    for k, (current, torque, line) in enumerate(rows):
        try:
            values[k] = float(current), float(torque)
        except (TypeError, ValueError):
            raise LegsimInputError(
                f"LOOP {str(path)!r} line {line}: {current!r}, {torque!r} are not two numbers"
            ) from None
    if not np.isfinite(values).all():
        raise LegsimInputError(f"LOOP {str(path)!r}: every current and torque must be finite")
    return values[:, 0], values[:, 1]


def _radii(text: str | None, largest_current_a: float) -> np.ndarray:
    if text is None:
        return np.linspace(0.0, DEFAULT_RADIUS_SHARE * largest_current_a, DEFAULT_PLAYS)
    try:
        radii = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise LegsimInputError(f"--radii {text!r}: expected numbers separated by commas, e.g. 0,0.05,0.1") from None
    if not (1 <= radii.size <= MAX_PLAYS and np.isfinite(radii).all() and radii[0] >= 0 and np.all(np.diff(radii) > 0)):
        raise LegsimInputError(f"--radii {text!r}: expected 1 to {MAX_PLAYS} finite radii, increasing from >= 0 A")
    return radii


def _toml_list(values: np.ndarray) -> str:
    return "[" + ",".join(f"{v:.6g}" for v in values) + "]"
