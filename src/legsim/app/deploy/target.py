"""What the exported library costs on the Cortex-M4F: .text/.data/.bss of its object, the
deepest stack of legsim_ctrl_init / legsim_ctrl_step (GCC's -fstack-usage and call graph), and
the symbols it takes from elsewhere (no malloc, free or printf may be among them)."""

from dataclasses import dataclass
from pathlib import Path

from legsim.control.codegen.toolchain import cross_compile_library, section_sizes, undefined_symbols, worst_stack_bytes

FORBIDDEN = ("malloc", "calloc", "realloc", "free", "printf", "fprintf", "sprintf", "puts", "fopen", "fwrite", "exit")


@dataclass
class TargetCost:
    """sizes {'text', 'data', 'bss'} [bytes] (text includes the constant parameters); stack_bytes
    the deepest of init and step; undefined the external symbols; forbidden those of FORBIDDEN."""

    sizes: dict[str, int]
    stack_bytes: int
    undefined: list[str]

    @property
    def forbidden(self) -> list[str]:
        return [name for name in self.undefined if name in FORBIDDEN]


def target_cost(folder: Path) -> TargetCost:
    """Cross-compile legsim_ctrl.c of ``folder`` (object, .su and .ci files beside it) and measure it."""
    obj = cross_compile_library(folder)
    stack = max(worst_stack_bytes(folder, entry) for entry in ("legsim_ctrl_init", "legsim_ctrl_step"))
    return TargetCost(section_sizes(obj), stack, undefined_symbols(obj, "arm-none-eabi-nm"))
