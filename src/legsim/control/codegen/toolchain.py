"""The C compilers and emulator the export uses, and the host build cached by source hash.

Both compilers build with ``-ffp-contract=off``: no multiply-add is fused into an FMA (the
Cortex-M4F has VFMA, x86-64 hosts may have FMA3), so every float operation rounds where the C
source (and the Python kernel it mirrors) says. A missing tool is a :class:`ToolMissing` naming
the Debian package that provides it.
"""

import hashlib
import os
import re
import shutil
import subprocess
import tempfile
from importlib import resources
from pathlib import Path

from legsim.control.codegen.render import SOURCE, GeneratedLibrary
from legsim.core.errors import LegsimInputError

HOST_FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared")
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
M4_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-ffp-contract=off")
DEBIAN_PACKAGES = {"cc": "gcc", "nm": "binutils", "arm-none-eabi-gcc": "gcc-arm-none-eabi",
                   "arm-none-eabi-size": "binutils-arm-none-eabi", "arm-none-eabi-nm": "binutils-arm-none-eabi",
                   "qemu-system-arm": "qemu-system-arm"}
SHARED_OBJECT = "liblegsim_ctrl.so"


class ToolMissing(LegsimInputError):
    """A compiler or emulator the command needs is not installed."""


def tool(name: str) -> str:
    """The path of ``name`` (the host compiler: $CC or cc), or ToolMissing naming its Debian package."""
    command = os.environ.get("CC", "cc") if name == "cc" else name
    found = shutil.which(command)
    if found is None:
        package = DEBIAN_PACKAGES.get(name, name)
        extra = " and libnewlib-arm-none-eabi" if name == "arm-none-eabi-gcc" else ""
        raise ToolMissing(f"{command} not found: install Debian's {package}{extra} (apt-get install {package})")
    return found


def cache_dir() -> Path:
    """Where compiled libraries are kept: $LEGSIM_CACHE_DIR, else $XDG_CACHE_HOME/legsim, else ~/.cache/legsim."""
    if os.environ.get("LEGSIM_CACHE_DIR"):
        return Path(os.environ["LEGSIM_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "legsim"


def write_sources(library: GeneratedLibrary, folder: Path) -> None:
    for name, text in library.files.items():
        (folder / name).write_text(text, encoding="utf-8")


def host_shared_object(library: GeneratedLibrary) -> Path:
    """The library built by the host compiler as a shared object (HOST_FLAGS), compiled once per
    generated source and compiler: cache_dir()/c/<sha256 of both>/liblegsim_ctrl.so."""
    compiler = tool("cc")
    key = hashlib.sha256(f"{library.digest}\0{compiler}\0{' '.join(HOST_FLAGS)}".encode()).hexdigest()[:32]
    folder = cache_dir() / "c" / key
    target = folder / SHARED_OBJECT
    if target.exists():
        return target
    folder.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=folder.parent))
    try:
        write_sources(library, work)
        run([compiler, *HOST_FLAGS, "-o", str(work / SHARED_OBJECT), str(work / SOURCE), "-lm"], work)
        work.rename(folder)  # atomic; a process that won the race leaves an equal library there
    except OSError:
        if not target.exists():
            raise
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return target


def run(command: list[str], cwd: Path, timeout_s: float = 120.0) -> str:
    """Run a build step; its stdout, or a RuntimeError with the tool's own message."""
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=timeout_s)
    if done.returncode != 0:
        raise RuntimeError(f"{Path(command[0]).name} failed ({done.returncode}): {done.stderr.strip()[:2000]}")
    return done.stdout


FIRMWARE_FILES = ("startup.c", "main.c", "link.ld")
M4_OPTIMISE = "-O2"


def write_firmware(folder: Path) -> None:
    """The PIL test firmware's sources (templates/firmware/) into ``folder``."""
    package = resources.files("legsim.control.codegen") / "templates" / "firmware"
    for name in FIRMWARE_FILES:
        (folder / name).write_text((package / name).read_text(encoding="utf-8"), encoding="utf-8")


def cross_compile_library(folder: Path) -> Path:
    """legsim_ctrl.c of ``folder`` compiled for the Cortex-M4F (M4_FLAGS, -O2) with GCC's stack usage
    and call graph (legsim_ctrl.su, legsim_ctrl.ci beside it): the object's path."""
    target = folder / "legsim_ctrl.o"
    run([tool("arm-none-eabi-gcc"), *STRICT_FLAGS, *M4_FLAGS, M4_OPTIMISE, "-fstack-usage", "-fcallgraph-info=su",
         "-c", SOURCE, "-o", target.name], folder)
    return target


def build_firmware(folder: Path) -> Path:
    """fw.elf: the library of ``folder`` with the PIL firmware (write_firmware), newlib with
    semihosting (rdimon specs) and its own start-up code (-nostartfiles)."""
    run([tool("arm-none-eabi-gcc"), "-std=c99", *M4_FLAGS, M4_OPTIMISE, "--specs=rdimon.specs", "-nostartfiles",
         "-T", "link.ld", "-o", "fw.elf", "startup.c", "main.c", SOURCE, "-lm"], folder)
    return folder / "fw.elf"


def section_sizes(path: Path) -> dict[str, int]:
    """{'text', 'data', 'bss'} [bytes] of an object or ELF (arm-none-eabi-size, Berkeley format:
    .text counts the code and the constant parameters in .rodata)."""
    line = run([tool("arm-none-eabi-size"), str(path)], path.parent).splitlines()[1].split()
    return {"text": int(line[0]), "data": int(line[1]), "bss": int(line[2])}


def undefined_symbols(path: Path, nm: str = "nm") -> list[str]:
    """The symbols an object or shared object takes from elsewhere (``nm -u``; nm: which nm)."""
    listing = run([tool(nm), "-u", str(path)], path.parent)
    return [line.split()[-1] for line in listing.splitlines() if line.strip()]


def worst_stack_bytes(folder: Path, entry: str = "legsim_ctrl_step") -> int:
    """Deepest stack [bytes] from ``entry`` along GCC's call graph (legsim_ctrl.ci, -fcallgraph-info=su):
    the sum of the frames on the costliest path; calls into libgcc and libc (soft-float, memset)
    are not counted (their frames are not in the graph)."""
    text = (folder / "legsim_ctrl.ci").read_text(encoding="utf-8")
    frames = {title: int(size) for title, size in
              re.findall(r'node: \{ title: "([^"]+)" label: "[^"]*\\n(\d+) bytes', text)}
    calls: dict[str, set[str]] = {}
    for source, target in re.findall(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
        calls.setdefault(source, set()).add(target)

    def deepest(name: str, seen: frozenset) -> int:  # the graph is acyclic: the library has no recursion
        below = [deepest(callee, seen | {name}) for callee in calls.get(name, ()) if callee in frames and callee not in seen]
        return frames.get(name, 0) + max(below, default=0)

    return deepest(entry, frozenset())
