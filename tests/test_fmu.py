"""``legsim export fmu``: the robot plant as an FMI 2.0 co-simulation FMU, checked with fmpy —
it passes fmpy's model-description validation, a 3 s closed loop with a PD written here stands
the robot within 1 cm, the FMU's outputs equal legsim's own loop under the same controller bit
for bit, and a non-finite input or a step that is not a whole number of control ticks is refused
with an FMI status other than OK."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from legsim.app.scenarios import load_config
from legsim.sim.external import external_torques
from legsim.sim.loop import Loop
from legsim.sim.rig import assemble

KP, KD = np.tile([80.0, 80.0, 60.0], 4), np.tile([2.0, 2.0, 1.0], 4)  # the default PID's gains, no integral
DT = 0.001  # [s] the communication step: one control tick
DURATION_S = 3.0


@pytest.fixture(scope="module")
def fmu_path(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fmu") / "robot.fmu"
    done = subprocess.run([sys.executable, "-m", "legsim", "export", "fmu", "stand", "--out", str(path)],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0 and done.stdout.strip() == str(path), done.stderr
    return path


def pd(q0: np.ndarray, q: np.ndarray, q_prev: np.ndarray, tau_ff: np.ndarray) -> np.ndarray:
    """τ = kp (q0 − q) − kd (q − q_prev)/dt + τ_ff: hold the standing pose."""
    return KP * (q0 - q) - KD * ((q - q_prev) / DT) + tau_ff


class FmuLoop:
    """The FMU instantiated in fmpy for DURATION_S; ``outputs()`` reads q, τ_ff and the trunk."""

    def __init__(self, path: Path):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        names = [v.name[len("tau_"):] for v in md.modelVariables if v.causality == "input"]
        self.q, self.ff = [self.vr[f"q_{n}"] for n in names], [self.vr[f"tau_ff_{n}"] for n in names]
        self.tau = [self.vr[f"tau_{n}"] for n in names]
        self.trunk = [self.vr[f"trunk_{a}"] for a in ("x", "y", "z", "qw", "qx", "qy", "qz")]
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="robot")  # fmt: skip
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0, stopTime=DURATION_S)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def outputs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        get = self.fmu.getReal
        return np.array(get(self.q)), np.array(get(self.ff)), np.array(get(self.trunk))

    def step(self, t: float, tau: np.ndarray, dt: float = DT) -> None:
        self.fmu.setReal(self.tau, list(tau))
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def legsim_loop_trunk() -> np.ndarray:
    """(n + 1, 7) the truth's trunk pose of the same PD on legsim's own loop (the FMU's config:
    stand for DURATION_S, the fall check off), read at each step as the FMU's outputs are."""
    _, cfg = load_config("stand", [], None, DURATION_S)
    rig = assemble(cfg)
    torques, tau_ff = external_torques(rig), np.zeros(12)
    torques.on_tick = lambda ref, fb, ff: tau_ff.__setitem__(slice(None), ff)
    loop = Loop(rig, np.random.default_rng(cfg.sim.seed))
    loop.fall_check = False
    q0 = loop.state.q.copy()
    q_prev, poses = q0.copy(), [np.concatenate([loop.truth.base_pos_w, loop.truth.base_quat])]
    for k in range(round(DURATION_S / DT)):
        q = loop.state.q.copy()
        torques.command[:] = pd(q0, q, q_prev, tau_ff)
        q_prev = q
        loop.advance((k + 1) * DT)
        poses.append(np.concatenate([loop.truth.base_pos_w, loop.truth.base_quat]))
    return np.array(poses)


def test_fmpy_validates_the_model_description(fmu_path):
    assert validate_fmu(str(fmu_path)) == []


def test_a_pd_in_fmpy_stands_the_robot_3_s_as_legsims_own_loop_does(fmu_path):
    """3000 steps of 1 ms: the trunk stays within 1 cm of the standing height (0.27 m), and
    every trunk pose equals legsim's own loop under the same PD bit for bit."""
    fmu = FmuLoop(fmu_path)
    try:
        q0, _, trunk = fmu.outputs()
        q_prev, poses = q0.copy(), [trunk]
        for k in range(round(DURATION_S / DT)):
            q, tau_ff, _ = fmu.outputs()
            fmu.step(k * DT, pd(q0, q, q_prev, tau_ff))
            q_prev = q
            poses.append(fmu.outputs()[2])
    finally:
        fmu.close()
    poses = np.array(poses)
    assert poses[0, 2] == pytest.approx(0.27, abs=0.005)
    assert np.max(np.abs(poses[:, 2] - poses[0, 2])) < 0.01
    np.testing.assert_array_equal(poses, legsim_loop_trunk())


@pytest.mark.parametrize("tau, dt", [([np.nan] + [0.0] * 11, DT), ([0.0] * 12, 0.0015)], ids=["nan-input", "half-tick"])
def test_an_input_or_step_it_cannot_take_is_an_fmi_error_status(fmu_path, tau, dt):
    fmu = FmuLoop(fmu_path)
    try:
        with pytest.raises(FMICallException) as err:
            fmu.step(0.0, np.array(tau), dt)
        assert err.value.status != 0  # fmi2OK
        fmu.step(0.0, np.zeros(12))  # the plant was left as it was: a good step still goes
    finally:
        fmu.close()
