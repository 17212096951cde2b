"""report.md of an export folder: parameters, numeric format, code size and stack on the
Cortex-M4F, SIL agreement and the closed-loop effect of the numeric format against float64, and,
for ``legsim export pil``, the PIL agreement."""

import json

import numpy as np

from legsim.app.deploy.pil import PilResult
from legsim.app.deploy.sil import ClosedLoop, relative_difference
from legsim.app.deploy.target import TargetCost
from legsim.control.codegen.render import GeneratedLibrary
from legsim.control.codegen.toolchain import HOST_FLAGS, M4_FLAGS, M4_OPTIMISE

FLOAT_RULES = (
    "Both builds use `-ffp-contract=off` (no fused multiply-add: the host's FMA3 and the M4F's VFMA stay "
    "unused), so each operation rounds once where the C source says, in the order of the Python kernel it "
    "mirrors. float64: the host C equals legsim's numba kernels (IEEE binary64 throughout); on the M4F "
    "double arithmetic is libgcc's soft float, also correctly rounded. float32: every constant is the "
    "float32 nearest to legsim's float64 value (`f` suffix), every operation single precision (no double "
    "promotion: the code compiles with -Wdouble-promotion)."
)


def export_report(title: str, library: GeneratedLibrary, cost: TargetCost | None, runs: dict[str, ClosedLoop],
                  pil: PilResult | None = None, note: str = "") -> str:
    """The markdown text. runs: label -> run, the Python float64 run first, the Python model the C
    was generated from next (when it is another), the C in the export's format last."""
    spec = library.spec
    lines = [f"# {title}", "", f"- law: `{spec.law}`{' inside the safety monitor' if spec.safety else ''}, "
             f"{spec.n} joints at {1.0 / spec.dt:g} Hz", f"- numeric format: `{library.numeric}`",
             f"- files: {', '.join(f'`{name}`' for name in library.files)} (sha256 {library.digest[:16]}…)"]
    if note:
        lines.append(f"- {note}")
    lines += ["", "## Parameters", "", "| parameter | value |", "| --- | --- |", *_parameter_rows(spec.summary), "",
              "## Numeric format", "", FLOAT_RULES, "", *_scaling_lines(spec), ""]
    lines += _cost_section(cost)
    lines += _sil_section(runs, library.numeric)
    if pil is not None:
        lines += _pil_section(pil)
    return "\n".join(lines) + "\n"


def _parameter_rows(parameters: dict, prefix: str = "") -> list[str]:
    """One table row per parameter (nested tables as dotted names; a list of equal values as one)."""
    rows = []
    for key, value in parameters.items():
        if isinstance(value, dict):
            rows += _parameter_rows(value, f"{prefix}{key}.")
            continue
        if isinstance(value, list) and value and all(v == value[0] for v in value):
            value = f"{json.dumps(value[0])} (all {len(value)})"
        else:
            value = json.dumps(value)
        rows.append(f"| {prefix}{key} | {value} |")
    return rows


def _cost_section(cost: TargetCost | None) -> list[str]:
    flags = " ".join((*M4_FLAGS, M4_OPTIMISE))
    if cost is None:
        return ["## Cortex-M4F cost", "", "Not measured: arm-none-eabi-gcc is not installed (Debian's gcc-arm-none-eabi).", ""]
    forbidden = ", ".join(cost.forbidden) or "none"
    return ["## Cortex-M4F cost", "", f"`arm-none-eabi-gcc {flags}`, object of legsim_ctrl.c (arm-none-eabi-size; "
            ".text includes the constant parameters):", "", "| .text | .data | .bss | worst-case stack |",
            "| --- | --- | --- | --- |",
            f"| {cost.sizes['text']} B | {cost.sizes['data']} B | {cost.sizes['bss']} B | {cost.stack_bytes} B |", "",
            "Worst-case stack: the deepest path of GCC's call graph (-fstack-usage, -fcallgraph-info=su) from "
            "legsim_ctrl_init or legsim_ctrl_step, libgcc/libc helpers excluded. External symbols: "
            f"{', '.join(cost.undefined) or 'none'}; of malloc/free/printf and other I/O: {forbidden}.", ""]


def _scaling_lines(spec) -> list[str]:
    """The Q formats (fractional bits per signal and joint) of a fixed-point export."""
    frac = next((f.value for f in spec.params if f.name == "frac"), None)
    if frac is None:
        return ["Q15/Q31 scalings: none (a floating-point export)."]
    names = ("position", "velocity", "error", "P term", "D term", "integral", "torque")
    rows = ["Q scalings (fractional bits f per joint: x = X·2^(−f); headroom over the bound the format "
            "was sized for: one bit, control/numeric_pid.py), the integers in int64 with floor shifts and saturation:",
            "", "| signal | f per joint |", "| --- | --- |"]
    return rows + [f"| {name} | {', '.join(str(int(v)) for v in row)} |" for name, row in zip(names, frac)]


def _summary_row(label: str, run: ClosedLoop) -> str:
    s = run.summary
    return (f"| {label} | {run.status} | {s['joint_rmse_rad']:.5f} | {s['energy_J']:.1f} | "
            f"{'yes' if run.status == 'fell' else 'no'} |")


def _sil_section(runs: dict[str, ClosedLoop], numeric: str) -> list[str]:
    labels = list(runs)
    model_label, candidate = labels[-2], runs[labels[-1]]
    reference, float64 = runs[model_label], runs[labels[0]]
    duration = len(reference.torques) * candidate.controller.dt
    equal = reference.torques.shape == candidate.torques.shape and (reference.torques == candidate.torques).all()
    relative = relative_difference(reference.torques, candidate.torques)
    same_shape = reference.torques.shape == candidate.torques.shape
    largest = float(np.max(np.abs(reference.torques - candidate.torques), initial=0.0)) if same_shape else float("inf")
    rmse_ratio = candidate.summary["joint_rmse_rad"] / max(float64.summary["joint_rmse_rad"], 1e-300)
    return ["## Software in the loop", "",
            f"The scenario, {duration:g} s closed loop, with the Python controller and with this C "
            f"(`{numeric}`, host cc {' '.join(HOST_FLAGS)}, loaded through cffi):", "",
            "| controller | status | joint RMSE [rad] | energy [J] | fell |", "| --- | --- | --- | --- | --- |",
            *(_summary_row(label, run) for label, run in runs.items()), "",
            f"Torque commands of the C against {model_label}: "
            f"{'bit for bit equal' if equal else 'not bit for bit equal'}, largest difference "
            f"{largest:.3g} N·m (relative {relative:.3g}) over {len(candidate.torques)} control ticks; joint RMSE "
            f"against float64 ×{rmse_ratio:.4f}. (Against a model in another format the difference is the numeric "
            "format's effect on the closed loop, not a defect.)", ""]


def _pil_section(pil: PilResult) -> list[str]:
    verdict = "bit for bit equal" if pil.bit_equal else f"differ from tick {pil.first_difference}"
    return ["## Processor in the loop", "",
            "QEMU's STM32F405 (`qemu-system-arm -M netduinoplus2 -semihosting-config enable=on,target=native`) "
            f"replayed the SIL run's {pil.steps} recorded input structs; its output structs {verdict} with the "
            f"host's (largest relative torque difference {pil.max_relative_torque:.3g}; QEMU {pil.qemu_wall_s:.1f} s "
            "wall). Instructions per step: not measured (Debian's QEMU ships no TCG plugins).", ""]
