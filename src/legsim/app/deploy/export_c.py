"""``legsim export c`` and ``legsim export pil``: build an export folder (generated C, the M4F's
cost, SIL and PIL checks, report.md) under a temporary name and rename it when complete."""

import shutil
import tempfile
from pathlib import Path

from legsim.app.deploy.pil import run_pil
from legsim.app.deploy.report import export_report
from legsim.app.deploy.sil import closed_loop
from legsim.app.deploy.target import target_cost
from legsim.control.codegen.describe import describe
from legsim.control.codegen.render import render
from legsim.control.codegen.toolchain import ToolMissing, tool, write_sources
from legsim.core.config import Config
from legsim.core.errors import LegsimInputError
from legsim.sim.rig import assemble


def check_new_folder(out: Path) -> None:
    """``out`` must not exist (an export never overwrites) and its parent must be creatable."""
    if out.exists():
        raise LegsimInputError(f"--out {str(out)!r} exists: an export writes a new folder; choose another name")


def export_c(cfg: Config, scenario: str, out: Path, numeric: str) -> Path:
    """The C library of ``cfg``'s joint controller in ``numeric`` with its report (the SIL check runs
    the scenario for its sim.duration_s) in the new folder ``out``."""
    tool("cc")
    library = render(describe(assemble(cfg).controller, numeric), numeric, origin=f"scenario {scenario}")

    def fill(folder: Path) -> None:
        write_sources(library, folder)
        cost = _cost_if_possible(folder)
        runs = sil_runs(cfg, numeric)
        text = export_report(f"C export: {cfg.control.joint} of {scenario}", library, cost, runs)
        (folder / "report.md").write_text(text, encoding="utf-8")

    return _publish(out, fill)


def export_pil(cfg: Config, scenario: str, out: Path, numeric: str) -> Path:
    """SIL run of ``cfg`` (its sim.duration_s) with the C in ``numeric`` recorded, replayed on QEMU's
    STM32F405, compared; the folder ``out`` gets the sources, firmware, records and report.md."""
    for name in ("cc", "arm-none-eabi-gcc", "arm-none-eabi-size", "qemu-system-arm"):
        tool(name)
    describe(assemble(cfg).controller, numeric)  # refuses what has no export before anything runs

    def fill(folder: Path) -> None:
        runs = sil_runs(cfg, numeric, record=True)
        candidate = runs[f"C {numeric}"]
        pil = run_pil(candidate, folder)
        cost = target_cost(folder)
        text = export_report(f"PIL: {cfg.control.joint} of {scenario} on QEMU's STM32F405", candidate.controller.library,
                             cost, runs, pil)
        (folder / "report.md").write_text(text, encoding="utf-8")

    return _publish(out, fill)


def sil_runs(cfg: Config, numeric: str, record: bool = False) -> dict:
    """The report's closed-loop runs: the Python controller in float64, the Python model in the
    config's control.numeric (when it is another), and the C in ``numeric`` (recorded if asked)."""
    model_numeric = cfg.control.numeric
    runs = {f"Python {model_numeric}": closed_loop(cfg, None)}
    if model_numeric != "float64":
        control = cfg.control.model_copy(update={"numeric": "float64"})
        runs = {"Python float64": closed_loop(cfg.model_copy(update={"control": control}), None)} | runs
    return runs | {f"C {numeric}": closed_loop(cfg, numeric, record)}


def _cost_if_possible(folder: Path):
    try:
        return target_cost(folder)
    except ToolMissing:
        return None


def _publish(out: Path, fill) -> Path:
    """fill(tmp) in a temporary sibling of ``out``, renamed to ``out`` when it returns; removed on failure."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        fill(tmp)
        for scratch in tmp.glob("*.o"):
            scratch.unlink()
        tmp.rename(out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out
