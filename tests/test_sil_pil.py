"""Software and processor in the loop: the default scenario with `control.implementation = "c"`
gives the Python controller's time series (float64: within 1e-12 relative — measured: bit for
bit); the exported library on QEMU's STM32F405 reproduces 2 s of the SIL run's recorded inputs
bit for bit; `legsim export c|pil` write their folders and refuse bad input with one line."""

import os

import numpy as np
import pytest

from cli_runner import legsim_inline
from legsim.app.deploy.pil import run_pil
from legsim.app.deploy.sil import closed_loop, relative_difference
from legsim.app.scenarios import load_config
from legsim.control.compiled import CompiledController
from legsim.control.codegen.toolchain import ToolMissing, tool

SIL_S = 2.0


def config(controller: str, *sets: str, duration_s: float = SIL_S):
    return load_config("default", [f'control.joint="{controller}"', *sets], 0, duration_s)[1]


def require_pil_tools() -> None:
    """Skip without the cross compiler or QEMU, unless LEGSIM_REQUIRE_PIL is set (make test sets it
    after installing them), where their absence fails."""
    try:
        for name in ("arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm", "qemu-system-arm"):
            tool(name)
    except ToolMissing as err:
        if os.environ.get("LEGSIM_REQUIRE_PIL"):
            pytest.fail(f"PIL tools required (LEGSIM_REQUIRE_PIL): {err}")
        pytest.skip(str(err))


@pytest.mark.parametrize("controller", ["pid", "fopid", "smc", "adrc"])
def test_sil_run_equals_the_python_run(controller):
    """2 s trot: every control tick's torque of the C (through the loop's controller slot, config
    control.implementation = "c") within 1e-12 relative of the Python model's, same summary."""
    python = closed_loop(config(controller), None)
    c_run = closed_loop(config(controller, 'control.implementation="c"'), None)
    assert isinstance(c_run.controller, CompiledController) and not isinstance(python.controller, CompiledController)
    assert python.status == c_run.status == "ok"
    assert len(python.torques) == len(c_run.torques) == round(SIL_S / 0.001)
    assert relative_difference(python.torques, c_run.torques) <= 1e-12
    for key in ("joint_rmse_rad", "energy_J", "distance_m"):
        assert c_run.summary[key] == pytest.approx(python.summary[key], rel=1e-12)


@pytest.mark.parametrize("controller,numeric", [("pid", "float32"), ("fopid", "float32"), ("pid", "float64")])
def test_pil_on_qemu_reproduces_the_sil_run_bit_for_bit(controller, numeric, tmp_path):
    """2 s of recorded input structs through the firmware on the emulated Cortex-M4F: every output
    struct equals the host SIL's byte for byte (no FMA contraction on either side)."""
    require_pil_tools()
    sil = closed_loop(config(controller), numeric, record=True)
    result = run_pil(sil, tmp_path)
    assert result.steps == 2000 and result.bit_equal and result.max_relative_torque == 0.0


def test_export_c_writes_the_library_and_its_report(tmp_path, capsys):
    out = tmp_path / "pid-c"
    code, stdout, _ = legsim_inline(["export", "c", "--out", str(out), "--check-s", "0.3", "--set",
                                     'control.implementation="c"'], capsys)  # as a SIL run folder's config has it
    assert code == 0 and stdout.strip().splitlines()[-1] == str(out)
    assert {"legsim_ctrl.h", "legsim_ctrl.c", "report.md"} <= {p.name for p in out.iterdir()}
    report = (out / "report.md").read_text()
    assert "bit for bit equal" in report and "| law.kp | [80.0, 80.0, 60.0, " in report and "-ffp-contract=off" in report
    assert not list(tmp_path.glob(".pid-c.partial-*"))


def test_export_pil_end_to_end(tmp_path, capsys):
    require_pil_tools()
    out = tmp_path / "pil"
    code, _, _ = legsim_inline(["export", "pil", "default", "--controller", "fopid", "--duration", "0.5",
                                "--out", str(out)], capsys)
    report = (out / "report.md").read_text()
    assert code == 0 and "output structs bit for bit equal with the host's" in report
    assert "| .text | .data | .bss | worst-case stack |" in report


@pytest.mark.parametrize("argv,message", [
    (["export", "pil", "default", "--controller", "lqr"], "--controller 'lqr': expected one of pid, smc, adrc, fopid"),
    (["export", "c", "--set", 'control.joint="smc"', "--numeric", "q15"], "q15"),  # smc has no Q model
    (["export", "c", "--set", 'control.joint="hybrid"'], "hybrid has no C export"),
    (["run", "--set", 'control.joint="hybrid"', "--set", 'control.implementation="c"'],  # the config refuses it
     "control.joint = hybrid has no C export; allowed: pid, smc, adrc, fopid"),
])
def test_bad_input_is_one_line_and_writes_nothing(argv, message, tmp_path, capsys):
    out = tmp_path / "export"
    code, stdout, stderr = legsim_inline([*argv, "--out", str(out)], capsys)
    assert code == 2 and message in stderr and len(stderr.strip().splitlines()) == 1, stderr
    assert not out.exists() and not list(tmp_path.iterdir())


def test_existing_folder_and_missing_compiler_are_refused(tmp_path, capsys, monkeypatch):
    existing = tmp_path / "there"
    existing.mkdir()
    code, _, stderr = legsim_inline(["export", "c", "--out", str(existing)], capsys)
    assert code == 2 and "exists: an export writes a new folder" in stderr and not list(existing.iterdir())
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    code, _, stderr = legsim_inline(["export", "c", "--out", str(tmp_path / "new")], capsys)
    assert code == 2 and "install Debian's gcc" in stderr and not (tmp_path / "new").exists()


@pytest.mark.parametrize("controller,numeric", [("pid", "q31"), ("fopid", "q31"), ("pid", "q15"), ("fopid", "float32")])
def test_reduced_format_sil_and_pil_bit_for_bit(controller, numeric, tmp_path):
    """control.numeric = q31, q15, float32: the C in the loop gives the Python model's torques bit for
    bit over 2 s of the default trot, and QEMU's M4F replays them bit for bit."""
    require_pil_tools()
    cfg = config(controller, f'control.numeric="{numeric}"')
    python, sil = closed_loop(cfg, None), closed_loop(cfg, numeric, record=True)
    assert python.status == sil.status == "ok" and np.array_equal(python.torques, sil.torques)
    result = run_pil(sil, tmp_path)
    assert result.steps == 2000 and result.bit_equal


def test_sil_safety_trip_and_leg_failure_match_the_python_monitor():
    """A leg failure at 0.2 s (its joints leave the C monitor's checks through ``ignore``) and a
    2 rad/s speed limit that trips the stop during the lie-down (RR_knee at 0.896 s, the failed RL
    joints ignored): the same event, at the same tick, the same torques."""
    sets = ['faults=[{at_s = 0.2, kind = "leg_failure", leg = "RL"}]', "control.safety.speed_limit_rad_s=2.0"]
    python = closed_loop(config("pid", *sets, duration_s=1.0), None)
    c_run = closed_loop(config("pid", *sets, 'control.implementation="c"', duration_s=1.0), None)
    assert python.summary["safety_events"] == c_run.summary["safety_events"]
    assert [e["time_s"] for e in c_run.summary["safety_events"]] == [0.896]
    assert np.array_equal(python.torques, c_run.torques)
