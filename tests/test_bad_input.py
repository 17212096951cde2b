"""Bad input of every command, kind by kind (integers too long for Python or TOML, inf and nan,
nesting deep enough to exhaust a recursion, bodies MuJoCo's compiler refuses, seeds beyond what
numpy and the result store hold, huge values echoed back, step counts that cannot finish, counts
and files and environment variables that do not fit): each ends in exit code 2, exactly one line
``legsim: error: ...`` on stderr naming what was wrong and what is allowed, no traceback, nothing
written, and no simulation started.

The cases run in this process (tests/cli_runner.legsim_inline) with the simulation entry points
replaced by a failure, so a case that slipped through validation fails at once instead of
simulating; the few that need a fresh interpreter (an environment variable read when mujoco is
imported, recursion from an empty stack) also run as a child process."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import viser
from cli_runner import legsim_inline, legsim_process

from legsim.app.campaign import run as campaign_run

from legsim.app.campaign import store as campaign_store

from legsim.app.campaign import tune_run as campaign_tune_run

from legsim.app.campaign import worker as campaign_worker

from legsim.app.output import rundir

from legsim.app.studies import fopid as study_fopid
from legsim.app.campaign.tune import make_study
from legsim.core.config.base import MAX_SEED, seed_range
from legsim.core.config.io import build_config, to_toml
from legsim.core.errors import LegsimInputError
from legsim.sim import loop

BIG_INT = "1" * 5000  # more digits than Python's int() reads (4300)
NEST = "[" * 3000 + "]" * 3000  # deeper than Python's recursion limit (1000)
HUGE = "x" * 60_000  # a 60 kB value
MAX_LINE = 1100  # an error line stays readable: errors.MAX_LINE_CHARS plus its marker


def _nested_tables(depth: int) -> str:
    return "a = " + "{ b = " * depth + "1" + " }" * depth + "\n"


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """Bad scenario files and campaign folders, outside the folder each case runs in."""
    folder = tmp_path_factory.mktemp("bad_inputs")
    (folder / "big_int.toml").write_text(f'description = "long seed"\n[sim]\nseed = {BIG_INT}\n')
    (folder / "nested_arrays.toml").write_text(f"faults = {NEST}\n")
    (folder / "nested_tables.toml").write_text(_nested_tables(3000))
    (folder / "deep_headers.toml").write_text("[" + ".".join(["a"] * 3000) + "]\nb = 1\n")
    (folder / "huge_float.toml").write_text(f"[sim]\nduration_s = {'9' * 400}.0\n")
    (folder / "binary.toml").write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff")
    (folder / "scenario.yaml").write_text("[sim]\nseed = 1\n")
    (folder / "a_folder.toml").mkdir()
    for name, spec in {"spec_not_object": [], "spec_no_tasks": {"kind": "sweep"},
                       "spec_bad_seed": {"kind": "sweep", "scenario": "default", "base": {}, "options": {},
                                         "time_limit_s": 60.0, "tasks": [{"index": 0, "overrides": {}, "seed": -1,
                                                                          "config_hash": "0"}]}}.items():  # fmt: skip
        (folder / name).mkdir()
        (folder / name / "spec.json").write_text(json.dumps(spec))
    (folder / "spec_nested").mkdir()
    (folder / "spec_nested" / "spec.json").write_text(NEST)
    return folder


@pytest.fixture
def no_simulation(monkeypatch):
    """Every way a command starts simulating or writing its folder fails the test."""

    def started(*_args, **_kwargs):
        raise AssertionError("bad input reached the simulation or the output folder")

    for module, name in ((loop, "run"), (campaign_worker, "run"), (study_fopid, "run"), (rundir, "publish"),
                         (rundir, "save_run"), (campaign_store, "create"), (campaign_run, "execute"),
                         (campaign_tune_run, "run_tuning"), (viser, "ViserServer")):  # fmt: skip
        monkeypatch.setattr(module, name, started)


SEED_2_63 = str(MAX_SEED + 1)
UNIFORM = "contact.mu_static=uniform(0.6,1.4)"
SIM_SEED_RANGE = "a seed must lie in 0 .. 9223372036854775807"
# (case id, CLI arguments, substrings the one line must contain); {in} = the inputs folder
CASES = [
    # integers of more than 4300 digits (Python's int() limit) or beyond TOML's 64 bits
    ("int-digits-set", ["config", "--set", f"sim.seed={BIG_INT}"], ["--set sim.seed", "more than 4300 digits"]),
    ("int-digits-file", ["run", "{in}/big_int.toml"], ["big_int.toml", "line 3", "more than 4300 digits"]),
    ("int-digits-grid", ["sweep", "--grid", f"control.pid.kp=1,{BIG_INT}"], ["--grid control.pid.kp", "4300 digits"]),
    ("int-digits-grid-range", ["sweep", "--grid", f"control.pid.kp=1:{BIG_INT}:1"], ["--grid", "4300 digits"]),
    ("int-digits-dist", ["sweep", "--random", "2", "--dist", f"sim.seed=randint(0,{BIG_INT})"], ["--dist sim.seed"]),
    ("int-digits-param", ["tune", "--param", f"control.pid.kp=1:{BIG_INT}"], ["--param control.pid.kp", "4300"]),
    ("int-digits-seed", ["run", "--seed", BIG_INT], ["--seed", "(5000 characters)", "at most 4300 digits"]),
    ("int-hex-beyond-64-bit", ["config", "--set", f"sim.seed=0x{'f' * 5000}"], ["sim.seed", "64-bit range"]),
    ("int-beyond-64-bit", ["config", "--set", "sim.seed=18446744073709551616"], ["sim.seed", "64-bit range"]),
    ("terrain-seed-beyond-64-bit", ["config", "--set", f"terrain.rough.seed={SEED_2_63}"], ["terrain.rough.seed"]),
    # inf, nan and floats too large for a double
    ("inf-gain", ["config", "--set", "control.pid.kp=1e999"], ["control.pid.kp = inf", "must be a finite number"]),
    ("nan-friction", ["config", "--set", "contact.mu_static=nan"], ["contact.mu_static = nan", "finite"]),
    ("inf-in-fault", ["config", "--set", 'faults=[{kind="push", at_s=1e999, force_N=10.0, duration_s=0.1}]'],
     ["faults.0.at_s", "finite"]),
    ("float-400-digits-file", ["config", "{in}/huge_float.toml"], ["sim.duration_s = inf", "finite"]),
    ("duration-inf", ["run", "--duration", "inf"], ["sim.duration_s", "finite"]),
    ("duration-nan", ["compare", "--duration", "nan"], ["sim.duration_s", "finite"]),
    ("grid-range-inf", ["sweep", "--grid", "control.pid.kp=0:inf:1"], ["three finite numbers"]),
    ("grid-range-nan-step", ["sweep", "--grid", "control.pid.kp=0:10:nan"], ["three finite numbers"]),
    ("grid-range-overflows", ["sweep", "--grid", "control.pid.kp=0:1e300:1e-300"], ["more than 100000 values"]),
    ("dist-inf", ["sweep", "--random", "2", "--dist", "contact.mu_static=uniform(0,inf)"], ["uniform", "low < high"]),
    ("dist-randint-beyond-int64", ["sweep", "--random", "2", "--dist", "sim.seed=randint(0,99999999999999999999)"],
     ["--dist sim.seed", "99999999999999999999 lies outside TOML's 64-bit range"]),
    ("param-inf", ["tune", "--param", "control.pid.kp=0:inf"], ["--param", "finite, LOW < HIGH"]),
    ("time-limit-nan", ["sweep", "--time-limit", "nan", "--grid", "control.pid.kp=60,80"], ["--time-limit", "finite"]),
    ("video-fps-nan", ["video", "{in}", "--fps", "nan"], ["--fps", "(0, 240]"]),
    ("live-rate-inf", ["live", "--rate", "inf"], ["--rate", "(0, 1]"]),
    # nesting deeper than the code that copies and validates it can recurse
    ("nested-set", ["config", "--set", f"faults={NEST}"], ["--set faults", "nested too deep", "16 levels"]),
    ("nested-arrays-file", ["run", "{in}/nested_arrays.toml"], ["nested_arrays.toml", "nested too deep"]),
    ("nested-tables-file", ["run", "{in}/nested_tables.toml"], ["nested_tables.toml", "nested"]),
    ("deep-table-headers", ["config", "{in}/deep_headers.toml"], ["deep_headers.toml", "more than 16 levels"]),
    ("nested-17-levels", ["config", "--set", "description=" + "[" * 17 + "]" * 17], ["more than 16 levels"]),
    ("deep-key", ["config", "--set", "a." * 3000 + "b=1"], ["a key of more than 16 parts"]),
    ("nested-grid", ["sweep", "--grid", f"faults={NEST}"], ["--grid faults", "nested"]),
    # bodies MuJoCo's compiler refuses (mass and inertia above mjMINVAL, geoms with length)
    ("tiny-trunk", ["run", "--set", "robot.body_size=[1e-9,1e-9,1e-9]"], ["robot.body_size", "lengths >= 0.001 m"]),
    ("tiny-shank-radius", ["run", "--set", "robot.shank_radius=1e-8"], ["robot.shank_radius", ">= 0.001 [m]"]),
    ("tiny-thigh-mass", ["run", "--set", "robot.thigh_mass=1e-12"], ["robot.thigh_mass", ">= 0.001 [kg]"]),
    ("zero-foot", ["check-model", "builtin:quadruped", "--set", "robot.foot_radius=0"], ["robot.foot_radius"]),
    ("tiny-biped-torso", ["run", "biped", "--set", "biped.torso_size=[1e-9,0.14,0.18]"], ["biped.torso_size"]),
    ("tiny-biped-foot", ["run", "biped", "--set", "biped.foot_width=1e-12"], ["biped.foot_width", ">= 0.001 [m]"]),
    ("tiny-thigh-inertia", ["run", "biped", "--set", "biped.thigh_inertia_scale=1e-12"], [">= 0.01"]),
    # seeds beyond numpy's Generator and the result store's int64 columns
    ("seed-2^63-run", ["run", "--seed", SEED_2_63], ["sim.seed", "must be <= 9223372036854775807"]),
    ("seed-2^63-sweep", ["sweep", "--seed", SEED_2_63, "--grid", "control.pid.kp=60,80"], [SIM_SEED_RANGE]),
    ("seed-last-beyond-sweep", ["sweep", "--seed", str(MAX_SEED), "--seeds", "2"],
     ["last run's seed would be 9223372036854775808", SIM_SEED_RANGE]),
    ("seed-last-beyond-faults", ["campaign", "faults", "--seed", str(MAX_SEED), "--seeds", "2", "--kinds", "push"],
     ["last run's seed", SIM_SEED_RANGE]),
    ("seed-2^63-tune", ["tune", "--param", "control.pid.kp=40:200", "--seed", SEED_2_63], [SIM_SEED_RANGE]),
    ("seed-2^63-compare", ["compare", "--seed", SEED_2_63], ["sim.seed", "<= 9223372036854775807"]),
    ("seed-2^63-live", ["live", "--seed", SEED_2_63], ["sim.seed", "<= 9223372036854775807"]),
    ("seed-2^63-analyze", ["analyze", "joint", "--set", f"sim.seed={SEED_2_63}"], ["sim.seed", "64-bit range"]),
    # huge values: cut in the line, which stays readable
    ("huge-string", ["config", "--set", f'control.pid.kp="{HUGE}"'], ["control.pid.kp", '"xxx', '…" (60000 characters)']),
    ("huge-key", ["config", "--set", f"sim.{HUGE}=1"], ["unknown key sim.xxx", "(60004 characters)", "allowed:"]),
    ("huge-robot-path", ["run", "--robot", HUGE], ["robot.source", "not a usable path", "at most 4096 characters"]),
    ("huge-controller", ["compare", "--controllers", f"pid,{HUGE}"], ["--controllers", "characters", "allowed:"]),
    ("huge-list", ["config", "--set", "control.pid.kp=[" + ", ".join(["1"] * 20000) + "]"], ["control.pid.kp"]),
    ("huge-table-check", ["config", "--set", f"control.pid.schedule.pitch_deg=[{', '.join(map(str, range(9999, 0, -1)))}]"],
     ["pitch_deg", "characters left out", "strictly increasing"]),
    # steps and rows a run cannot finish or hold
    ("physics-dt-tiny", ["run", "--set", "sim.physics_dt=1e-9"], ["sim.physics_dt", "must be >= 1e-05 [s]"]),
    ("physics-steps", ["run", "--set", "sim.physics_dt=1e-5", "--duration", "3600"], ["physics steps", "1e+08"]),
    ("log-rows", ["run", "--set", "sim.log_dt=0.001", "--duration", "3600"], ["logged rows", "raise sim.log_dt"]),
    ("terrain-cells", ["run", "rough", "--set", "terrain.rough.extent_x=[-1e6,1e6]"], ["grid cells", "resolution"]),
    ("duration-below-step", ["run", "--duration", "1e-12"], ["sim.duration_s", "multiple of sim.physics_dt"]),
    # counts of runs, seeds and workers
    ("too-many-seeds", ["sweep", "--seeds", "1000000000000"], ["--seeds", "1 .. 100000"]),
    ("too-many-samples", ["sweep", "--random", "100000000000", "--dist", UNIFORM], ["--random", "1 .. 100000"]),
    ("too-many-workers", ["sweep", "--workers", "100000000"], ["--workers", "whole number in 1 .."]),
    ("too-many-points", ["sweep", "--grid", "control.pid.kp=1:100000:1", "--grid", "control.pid.kd=1:100000:1"],
     ["10000000000 parameter points", "more than 100000 runs"]),
    ("too-many-runs", ["sweep", "--grid", "control.pid.kp=1:1000:1", "--seeds", "1000"], ["1000000 runs"]),
    ("zero-trials", ["tune", "--param", "control.pid.kp=40:200", "--trials", "0"], ["--trials", "1 .. 100000"]),
    ("study-seeds", ["study", "fopid-vs-pid", "--seeds", "100000"], ["--seeds", "1 .. 1000"]),
    ("empty-controllers", ["compare", "--controllers", ""], ["--controllers", "pid, smc"]),
    ("empty-fault-kinds", ["campaign", "faults", "--kinds", ""], ["--kinds", "push"]),
    # files and folders
    ("scenario-folder", ["run", "{in}/a_folder.toml"], ["a_folder.toml", "is a folder"]),
    ("scenario-extension", ["run", "{in}/scenario.yaml"], ["scenario.yaml", "expected a .toml file"]),
    ("scenario-binary", ["run", "{in}/binary.toml"], ["binary.toml", "not UTF-8"]),
    ("scenario-name-too-long", ["config", "a" * 5000 + ".toml"], ["(5005 characters)", "File name too long"]),
    ("resume-not-object", ["sweep", "--resume", "{in}/spec_not_object"], ["spec.json", "expected a JSON object"]),
    ("resume-no-tasks", ["sweep", "--resume", "{in}/spec_no_tasks"], ["spec.json", "missing or of the wrong type"]),
    ("resume-bad-seed", ["sweep", "--resume", "{in}/spec_bad_seed"], ["spec.json", "run 0", "sim.seed = -1"]),
    ("resume-nested", ["sweep", "--resume", "{in}/spec_nested"], ["spec_nested", "unreadable spec.json"]),
    # the interfaces to other tools (docs/interfaces.md)
    ("bridge-no-endpoint", ["bridge"], ["give one of --endpoint tcp://127.0.0.1:PORT", "--serial PORT"]),
    ("bridge-endpoint-and-serial", ["bridge", "--endpoint", "tcp://127.0.0.1:5555", "--serial", "/dev/null"],
     ["give one of --endpoint"]),
    ("bridge-serial-missing", ["bridge", "--serial", "{in}/no-such-port"], ["--serial", "cannot open"]),
    ("bridge-not-tcp", ["bridge", "--endpoint", "udp://127.0.0.1:5555"], ["--endpoint", "expected tcp://HOST:PORT"]),
    ("bridge-no-port", ["bridge", "--endpoint", "tcp://127.0.0.1"], ["expected tcp://HOST:PORT"]),
    ("bridge-remote", ["bridge", "--endpoint", "tcp://0.0.0.0:5555"], ["not a loopback address", "--allow-remote"]),
    ("bridge-host-name", ["bridge", "--endpoint", "tcp://example.org:5555"], ["an IP address or localhost"]),
    ("bridge-timeout-nan", ["bridge", "--endpoint", "tcp://127.0.0.1:5555", "--timeout", "nan"], ["--timeout", "(0, 60]"]),
    ("bridge-bad-scenario", ["bridge", "nowhere", "--endpoint", "tcp://127.0.0.1:5555"], ["nowhere"]),
    ("export-mcap-not-a-run", ["export", "mcap", "{in}/a_folder.toml"], ["a_folder.toml", "not a run folder"]),
    ("export-dbc-out-folder", ["export", "dbc", "--out", "{in}"], ["--out", "is a folder"]),
    ("export-fmu-not-fmu", ["export", "fmu", "--out", "{in}/robot.zip"], ["--out", "ending in .fmu"]),
    ("export-fmu-bad-key", ["export", "fmu", "--set", "contact.stifness=1"], ["unknown key contact.stifness"]),
    # values of the wrong kind
    ("faults-not-list", ["config", "--set", "faults=3"], ["faults = 3", "list of tables"]),
    ("date-for-gain", ["config", "--set", "control.pid.kp=[1979-05-27, 1, 2]"], ["control.pid.kp", "1979-05-27"]),
]


def _listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize("args, expected", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2_nothing_written(args, expected, inputs, no_simulation, tmp_path, monkeypatch,
                                                      capsys):  # fmt: skip
    monkeypatch.chdir(tmp_path)  # default --out runs/ would appear here
    before = _listing(inputs)
    code, out, err = legsim_inline([a.replace("{in}", str(inputs)) for a in args], capsys)
    lines = err.splitlines()
    assert code == 2 and len(lines) == 1, err[-2000:]
    assert lines[0].startswith("legsim: error: ") and "Traceback" not in err
    assert len(lines[0]) <= MAX_LINE, lines[0][:300]
    for text in expected:
        assert text in lines[0], lines[0][:MAX_LINE]
    assert out == ""
    assert list(tmp_path.iterdir()) == []  # no run folder, campaign folder, runs/ or temporary folder
    assert _listing(inputs) == before  # a resumed campaign folder was not written to


def test_out_on_a_virtual_file_system_is_refused_before_simulating(no_simulation, tmp_path, monkeypatch, capsys):
    """/proc passes os.access for root but takes no folder: the run must say so before simulating."""
    if not Path("/proc/self").is_dir():
        pytest.skip("no /proc")
    monkeypatch.chdir(tmp_path)
    code, _, err = legsim_inline(["run", "--out", "/proc/legsim-runs"], capsys)
    assert code == 2 and err.splitlines() == [
        "legsim: error: --out '/proc/legsim-runs': cannot create a folder in '/proc' (No such file or directory)"]
    assert list(tmp_path.iterdir()) == []


# cases that need a fresh interpreter: MUJOCO_GL is read when mujoco is first imported, and a
# recursion starting from an empty stack
CHILD_CASES = [
    ("mujoco-gl", {"MUJOCO_GL": "bogus"}, ["run"], ["MUJOCO_GL='bogus'", "egl, osmesa"]),
    ("nested-set", {}, ["run", "--set", f"faults={NEST}"], ["nested too deep"]),
    ("int-digits", {}, ["sweep", "--grid", f"sim.seed={BIG_INT}"], ["4300 digits"]),
]


@pytest.mark.parametrize("env, args, expected", [c[1:] for c in CHILD_CASES], ids=[c[0] for c in CHILD_CASES])
def test_bad_input_in_a_child_process(env, args, expected, tmp_path, monkeypatch):
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    result = legsim_process(*args, cwd=tmp_path, timeout_s=120)
    assert result.returncode == 2 and len(result.stderr.splitlines()) == 1, result.stderr[-2000:]
    assert all(text in result.stderr for text in expected), result.stderr
    assert result.stdout == "" and list(tmp_path.iterdir()) == []


def test_the_largest_seed_is_taken_everywhere_a_seed_goes(tmp_path):
    """The bound is where the seed still fits: sim.seed = 2^63 - 1 validates, is written to
    config.toml and read back, fits the result store's int64 column, seeds numpy's Generator and
    the tuner's TPE sampler; one more is refused."""
    cfg = build_config({"sim": {"seed": MAX_SEED}})
    assert tomllib.loads(to_toml(cfg))["sim"]["seed"] == MAX_SEED
    assert pa.Table.from_pylist([{"seed": cfg.sim.seed}]).column("seed").type == pa.int64()
    assert np.random.default_rng(cfg.sim.seed).integers(10) >= 0
    assert make_study("minimize", MAX_SEED).sampler is not None
    assert list(seed_range(MAX_SEED - 1, 2)) == [MAX_SEED - 1, MAX_SEED]
    with pytest.raises(LegsimInputError, match="the last run's seed would be 9223372036854775808"):
        seed_range(MAX_SEED - 1, 3)
