"""The C export (control/codegen/): the generated library compiles cleanly for the host and the
Cortex-M4F in every format, takes nothing from malloc/free/printf, and computes what the Python
controllers compute — bit for bit in float64 on the same inputs, trips of the safety monitor
included — and the loop's `control.implementation = "c"` runs it (SIL)."""

import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from legsim.app.scenarios import load_config
from legsim.control.base import JointFeedback, JointReference
from legsim.control.codegen.describe import ExportRefused, describe
from legsim.control.codegen.render import render
from legsim.control.codegen.toolchain import STRICT_FLAGS, ToolMissing, tool, write_sources
from legsim.control.compiled import CompiledController
from legsim.core.layout import QUADRUPED
from legsim.sim.controllers import JointModel, make_controller

N = QUADRUPED.n_joints
VARIANTS = {  # every law and option the templates branch on
    "pid": [],
    "pid_back_calculation": ['control.pid.anti_windup="back_calculation"', "control.pid.ki=40"],
    "pid_plain": ['control.pid.anti_windup="none"', "control.pid.ki=20", "control.pid.derivative_filter_hz=0",
                  'control.pid.derivative_on="measurement"'],
    "fopid": ['control.joint="fopid"', "control.fopid.ki=30"],
    "fopid_oustaloup": ['control.joint="fopid"', 'control.fopid.method="oustaloup"', "control.fopid.ki=30",
                        'control.fopid.anti_windup="back_calculation"', "control.fopid.derivative_filter_hz=200"],
    "fopid_measurement": ['control.joint="fopid"', "control.fopid.ki=30", 'control.fopid.anti_windup="back_calculation"',
                          'control.fopid.derivative_on="measurement"', "control.fopid.derivative_filter_hz=200"],
    "smc_adaptive": ['control.joint="smc"', "control.smc.adaptive=true"],
    "smc_sign": ['control.joint="smc"', "control.smc.boundary_layer=0"],
    "adrc": ['control.joint="adrc"'],
}
M4 = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]


def joint_model() -> JointModel:
    """A quadruped's joint model without MuJoCo: inertias, ranges and limits of the default robot's size."""
    lower, upper = np.tile([-0.8, -1.6, -2.7], 4), np.tile([0.8, 2.6, -0.5], 4)
    return JointModel(inertia=np.tile([0.021, 0.021, 0.0069], 4), q_lower=lower, q_upper=upper,
                      torque_limit=np.full(N, 31.5), no_load_speed=21.3, step_frequency_hz=2.5,
                      joint_names=QUADRUPED.joint_names, layout=QUADRUPED, electrical_lag_s=0.0005)


def controller(variant: str):
    return make_controller(load_config("default", VARIANTS[variant], None, None)[1], joint_model())


def require(name: str) -> str:
    """The tool's path; skipped without it unless LEGSIM_REQUIRE_PIL (make test installs the tools)."""
    try:
        return tool(name)
    except ToolMissing as err:
        if os.environ.get("LEGSIM_REQUIRE_PIL"):
            pytest.fail(f"required for the PIL tests: {err}")
        pytest.skip(str(err))


@pytest.mark.parametrize("numeric", ["float64", "float32"])
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_generated_code_compiles_strictly_and_uses_no_heap_or_io(variant, numeric, tmp_path):
    """cc -std=c99 -Wall -Wextra -Werror -pedantic (and -Wdouble-promotion: float32 code has no double
    operation) and arm-none-eabi-gcc for the M4F; nm lists no malloc, free, printf among the symbols."""
    write_sources(render(describe(controller(variant), numeric), numeric), tmp_path)
    warnings = [*STRICT_FLAGS, "-Wdouble-promotion", "-Wconversion", "-c", "legsim_ctrl.c"]
    for compiler, extra, nm in ((tool("cc"), [], "nm"), (require("arm-none-eabi-gcc"), M4, "arm-none-eabi-nm")):
        done = subprocess.run([compiler, *warnings, *extra, "-o", "lib.o"], cwd=tmp_path, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        symbols = subprocess.run([nm, "lib.o"], cwd=tmp_path, capture_output=True, text=True, check=True).stdout
        names = {line.split()[-1] for line in symbols.splitlines()}
        assert {"legsim_ctrl_init", "legsim_ctrl_step", "legsim_params"} <= names
        assert not names & {"malloc", "calloc", "realloc", "free", "printf", "puts", "fopen", "fwrite"}, names


def random_ticks(rng, steps: int, mass: bool):
    """Reference and feedback of ``steps`` ticks: smooth references, noisy measurements, a tenth of
    the ticks with 10x errors that saturate the torque; M a symmetric positive-definite matrix."""
    phase = np.linspace(0.0, 8.0 * np.pi, steps)[:, None] + rng.uniform(0, 6.3, N)
    q_ref = 0.3 * np.sin(phase) + np.tile([0.0, 0.7, -1.4], 4)
    big = (rng.random(steps) < 0.1)[:, None] * rng.normal(0, 0.3, (steps, N))
    for k in range(steps):
        fb = JointFeedback.zeros(N)
        fb.q[:] = q_ref[k] + rng.normal(0, 0.01, N) + big[k]
        fb.qd[:] = rng.normal(0, 2.0, N)
        if mass:
            a = rng.normal(0, 0.05, (N, N))
            fb.mass_matrix[:] = a @ a.T + np.diag(np.tile([0.021, 0.021, 0.0069], 4))
        ref = JointReference(q_ref[k].copy(), 0.3 * np.cos(phase[k]), -0.3 * np.sin(phase[k]))
        yield ref, fb, rng.normal(0, 2.0, N)


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_float64_c_equals_the_python_controller_bit_for_bit(variant):
    """2000 ticks of random inputs (saturating ones included): the C library's torques and Σe² are
    the Python kernels' own doubles (same operations, same order, no FMA contraction)."""
    python, c = controller(variant), controller(variant)
    compiled = CompiledController(c, "float64")
    rng = np.random.default_rng(17)
    python.reset()
    compiled.reset()
    saturated = 0
    for ref, fb, tau_ff in random_ticks(rng, 2000, compiled.uses_mass_matrix):
        expected = python.step(ref, fb, tau_ff).copy()
        got = compiled.step(ref, fb, tau_ff)
        assert np.array_equal(expected, got), (variant, expected - got)
        assert python.error_sq == compiled.error_sq
        saturated += int(np.any(np.abs(expected) >= 31.5))
    assert saturated > 20  # the limits were exercised
    assert not python.tripped and not compiled.tripped


@pytest.mark.parametrize("fault", ["nan", "limit"])
def test_safety_monitor_trips_in_c_as_in_python(fault):
    """A NaN in q trips at once; q beyond its range trips on the 3rd violating tick; after the trip both
    give the damping torque clip(−k_damp·qd) and log the same event."""
    python, compiled = controller("pid"), CompiledController(controller("pid"), "float64")
    for c in (python, compiled):
        c.reset()
    rng = np.random.default_rng(3)
    for k, (ref, fb, tau_ff) in enumerate(random_ticks(rng, 40, False)):
        if k >= 10:
            fb.q[4] = np.nan if fault == "nan" else 3.0  # FR_hip beyond q_max + margin
        expected = python.step(ref, fb, tau_ff).copy()
        assert np.array_equal(expected, compiled.step(ref, fb, tau_ff), equal_nan=True)
        assert python.tripped == compiled.tripped
    assert compiled.tripped and compiled.events == python.events
    assert compiled.events[0]["time_s"] == pytest.approx((10 if fault == "nan" else 12) * 0.001)
    np.testing.assert_array_equal(compiled.torque, np.clip(-1.0 * fb.qd, -31.5, 31.5))


def test_refused_controllers_and_formats_name_what_is_allowed():
    cfg = load_config("default", ['control.joint="hybrid"'], None, None)[1]
    with pytest.raises(ExportRefused, match="hybrid has no C export; exportable: control.joint = pid"):
        describe(make_controller(cfg, joint_model()))
    with pytest.raises(ExportRefused, match="--numeric q15: the smc export of this controller supports float64, float32"):
        describe(controller("smc_adaptive"), "q15")
    with pytest.raises(ExportRefused, match="numeric format 'float16'"):
        describe(controller("pid"), "float16")


def test_the_host_build_is_cached_by_source_hash(tmp_path, monkeypatch):
    """The same source loads the cached shared object; another source compiles anew."""
    monkeypatch.setenv("LEGSIM_CACHE_DIR", str(tmp_path))
    first = CompiledController(controller("pid"), "float64")
    objects = list(tmp_path.glob("c/*/liblegsim_ctrl.so"))
    assert len(objects) == 1
    mtime = objects[0].stat().st_mtime_ns
    CompiledController(controller("pid"), "float64")
    assert objects[0].stat().st_mtime_ns == mtime and len(list(tmp_path.glob("c/*/liblegsim_ctrl.so"))) == 1
    CompiledController(controller("pid"), "float32")
    assert len(list(tmp_path.glob("c/*/liblegsim_ctrl.so"))) == 2
    assert first.library.digest != CompiledController(controller("pid"), "float32").library.digest


def test_float32_code_is_single_precision_throughout():
    """Every literal has an f suffix and the math calls are the float ones (no silent double)."""
    files = render(describe(controller("smc_adaptive"), "float32"), "float32").files
    assert "typedef float legsim_real_t" in files["legsim_ctrl.h"]
    code = re.sub(r"/\*.*?\*/", "", files["legsim_ctrl.c"], flags=re.S)
    literals = re.findall(r"(?<![\w.])(\d+\.\d*(?:e[-+]?\d+)?)(f?)", code)
    assert literals and all(suffix == "f" for _, suffix in literals)
    assert "fabsf(" in code and "copysignf(" in code and "fabs(" not in code.replace("fabsf(", "")


@pytest.mark.parametrize("numeric", ["float32", "q31", "q15"])
@pytest.mark.parametrize("variant", ["pid", "pid_back_calculation", "pid_plain", "fopid", "fopid_measurement"])
def test_reduced_format_c_equals_the_python_model_bit_for_bit(variant, numeric, tmp_path):
    """With control.numeric the C is generated from the reduced-format model (Float32Pid, QPid,
    Float32Fopid, QFopid inside the safety monitor): it compiles strictly for both targets and gives
    the model's torques bit for bit on 2000 random ticks, saturating ones included (Q: int64
    arithmetic, floor shifts, CMSIS DF1 D filter, GL weights as integers)."""
    cfg = load_config("default", [*VARIANTS[variant], f'control.numeric="{numeric}"'], None, None)[1]
    python, model = make_controller(cfg, joint_model()), make_controller(cfg, joint_model())
    assert type(python.inner).__name__.startswith(("Float32", "Q"))
    write_sources(render(describe(model, numeric), numeric), tmp_path)
    for compiler, extra in ((tool("cc"), []), (require("arm-none-eabi-gcc"), M4)):
        done = subprocess.run([compiler, *STRICT_FLAGS, *extra, "-c", "legsim_ctrl.c", "-o", "lib.o"], cwd=tmp_path,
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    compiled = CompiledController(model, numeric)
    python.reset()
    compiled.reset()
    for ref, fb, tau_ff in random_ticks(np.random.default_rng(11), 2000, False):
        assert np.array_equal(python.step(ref, fb, tau_ff), compiled.step(ref, fb, tau_ff))
