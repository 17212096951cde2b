"""Processor in the loop: the exported library in a small firmware on QEMU's STM32F405 board
(netduinoplus2, a Cortex-M4F), replaying a SIL run's recorded inputs through semihosting; its
outputs are compared byte for byte with the host's.

The firmware (control/codegen/templates/firmware/) reads inputs.bin (one legsim_inputs_t per
control tick), steps the controller and writes outputs.bin (the two struct sizes, then one
legsim_outputs_t per tick); the struct layouts of the host and of the AAPCS agree (checked: the
sizes are compared first).
"""

import struct
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from legsim.app.deploy.sil import ClosedLoop, relative_difference
from legsim.control.codegen.toolchain import build_firmware, tool, write_firmware, write_sources

QEMU_ARGS = ("-M", "netduinoplus2", "-nographic", "-semihosting-config", "enable=on,target=native")


@dataclass
class PilResult:
    """steps compared; bit_equal (every output struct equal byte for byte); first_difference
    (the first tick that differs, None); max_relative_torque the largest relative torque
    difference; qemu_wall_s the emulator's wall time [s]; firmware_sizes text/data/bss of fw.elf."""

    steps: int
    bit_equal: bool
    first_difference: int | None
    max_relative_torque: float
    qemu_wall_s: float


def run_pil(sil: ClosedLoop, folder: Path, timeout_s: float = 300.0) -> PilResult:
    """Build the firmware for ``sil``'s C library in ``folder``, run it on QEMU over the recorded
    inputs and compare its outputs with the host's. RuntimeError when the firmware fails."""
    compiled = sil.controller
    write_sources(compiled.library, folder)
    write_firmware(folder)
    elf = build_firmware(folder)
    (folder / "inputs.bin").write_bytes(sil.inputs)
    (folder / "outputs_host.bin").write_bytes(sil.outputs)
    start = time.perf_counter()
    done = subprocess.run([tool("qemu-system-arm"), *QEMU_ARGS, "-kernel", elf.name], cwd=folder,
                          capture_output=True, text=True, timeout=timeout_s)
    wall_s = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"the PIL firmware exited with {done.returncode}: {(done.stdout + done.stderr).strip()[:500]}")
    data = (folder / "outputs.bin").read_bytes()
    in_size, out_size = struct.unpack("<II", data[:8])
    if (in_size, out_size) != compiled.struct_sizes:
        raise RuntimeError(f"struct sizes differ: firmware {in_size}, {out_size} bytes, host {compiled.struct_sizes}")
    device = data[8:]
    return _compare(sil.outputs, device, out_size, compiled, wall_s)


def _compare(host: bytes, device: bytes, out_size: int, compiled, wall_s: float) -> PilResult:
    steps = len(host) // out_size
    records = [(host[i * out_size:(i + 1) * out_size], device[i * out_size:(i + 1) * out_size]) for i in range(steps)]
    first = next((i for i, (a, b) in enumerate(records) if a != b), None)
    dtype, n = compiled._torque.dtype, compiled.n
    torque = lambda blob: np.array([np.frombuffer(blob[i * out_size:i * out_size + n * dtype.itemsize], dtype=dtype)
                                    for i in range(len(blob) // out_size)], dtype=float).reshape(-1, n)
    host_torque, device_torque = torque(host), torque(device)
    relative = relative_difference(host_torque, device_torque)
    equal = first is None and len(device) == len(host)
    return PilResult(steps, equal, first if first is not None or equal else min(steps, len(device) // out_size),
                     relative, wall_s)
