"""Cost of the exported C controllers: the host's 12-joint step and the Cortex-M4F's code size.

For each exportable controller of the default scenario (inside its safety monitor, as exported),
in float64 and float32: the host C step [µs] (benchmarks/c_step_timer.c compiled with the
export's host flags, -O2 -ffp-contract=off, fastest of 5 × 200000 steps over prepared inputs) and
the M4F object's .text/.data/.bss and worst-case stack (arm-none-eabi-gcc -O2). Targets: host
PID < 1 µs, FOPID (N = 100 GL terms) < 15 µs; M4F PID .text < 4 KiB:

    .venv/bin/python benchmarks/bench_c_export.py [--steps 200000]
"""

import argparse
import subprocess
import tempfile
from pathlib import Path

from legsim.app.deploy.target import target_cost
from legsim.control.codegen.describe import EXPORTABLE, describe
from legsim.control.codegen.render import SOURCE, render
from legsim.control.codegen.toolchain import tool, write_sources
from legsim.core.config.io import build_config
from legsim.sim.rig import assemble

TIMER = Path(__file__).with_name("c_step_timer.c")
TARGETS_US = {"pid": 1.0, "fopid": 15.0}


def host_step_us(folder: Path, uses_mass: bool, steps: int) -> float:
    exe = folder / "timer"
    define = ["-DLEGSIM_WITH_MASS"] if uses_mass else []
    subprocess.run([tool("cc"), "-std=c99", "-O2", "-ffp-contract=off", *define, "-I", str(folder), "-o", str(exe),
                    str(TIMER), str(folder / SOURCE), "-lm"], check=True)
    out = subprocess.run([str(exe), str(steps)], capture_output=True, text=True, check=True).stdout
    assert "tripped=0" in out, f"the safety monitor tripped on the timing inputs: {out}"
    return float(out.split()[0]) / 1000.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200000, help="steps per timing repeat")
    args = parser.parse_args()
    print(f"{'controller':<10} {'format':<8} {'host µs/step':>12} {'M4 .text':>9} {'.data':>6} {'.bss':>5} {'stack':>6}")
    for kind in EXPORTABLE:
        controller = assemble(build_config({"control": {"joint": kind}})).controller
        for numeric in ("float64", "float32"):
            library = render(describe(controller, numeric), numeric)
            with tempfile.TemporaryDirectory() as tmp:
                folder = Path(tmp)
                write_sources(library, folder)
                cost_us = host_step_us(folder, library.spec.uses_mass_matrix, args.steps)
                m4 = target_cost(folder)
            target = f"  (target < {TARGETS_US[kind]:g} µs)" if kind in TARGETS_US else ""
            print(f"{kind:<10} {numeric:<8} {cost_us:12.3f} {m4.sizes['text']:9d} {m4.sizes['data']:6d} "
                  f"{m4.sizes['bss']:5d} {m4.stack_bytes:6d}{target}")


if __name__ == "__main__":
    main()
