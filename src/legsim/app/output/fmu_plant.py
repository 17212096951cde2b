"""The FMU's model (``legsim export fmu``): the robot plant — MuJoCo, contact, motors, sensors,
buses, estimator, safety stop — as an FMI 2.0 co-simulation slave (pythonfmu), stepped by the
one loop (sim/loop.py) with the joint torques from the FMU's inputs (sim/external.py).

pythonfmu copies this file into the FMU; it reads the scenario's resolved config from the FMU's
resources (``legsim_config.toml``) and imports legsim from the Python that loads the FMU.

Inputs: ``tau_<joint>`` [N·m], the joint torque commands (clipped at the torque limit, then the
command bus and the motors as in ``legsim run``), held over the step. Outputs: ``q_<joint>``
[rad] the encoder angles as the joint-state bus delivered them; ``gyro_x..z`` [rad/s] and
``accel_x..z`` [m/s²] the IMU as its bus delivered it; the truth ``trunk_x..z`` [m],
``trunk_qw..qz``; ``force_<leg>_x..z`` [N] each foot's contact force (world); ``tau_ff_<joint>``
[N·m] the model's gravity feed-forward at the last control tick (what legsim's own controllers
add). Parameters (set before initialisation): PARAMETERS below.

A step must be a positive multiple of sim.control_dt; a non-finite input or a bad step is
refused with fmi2Error (the state is left as it was); a fall ends nothing (the plant goes on);
a diverged simulation is fmi2Error.
"""

from pathlib import Path
from xml.etree.ElementTree import SubElement

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

from legsim.app.scenarios import load_config
from legsim.core.layout import layout_of
from legsim.sim.external import external_torques
from legsim.sim.loop import Loop
from legsim.sim.rig import assemble

CONFIG_FILE = "legsim_config.toml"
# the scenario's numeric keys the FMU takes as parameters (those the robot's config has)
PARAMETERS = ("contact.stiffness", "contact.damping", "contact.mu_static", "contact.mu_dynamic", "robot.body_mass",
              "actuator.friction.static_torque", "actuator.friction.coulomb_torque", "actuator.friction.viscous",
              "buses.command.delay_s", "buses.joint_state.delay_s", "buses.imu.delay_s")  # fmt: skip
AXES = "xyz"


def _key(cfg, dotted: str):
    """The value of a dotted key of a Config (None when the config has no such key)."""
    node = cfg
    for part in dotted.split("."):
        node = getattr(node, part, None)
        if node is None:
            return None
    return node


class LegsimPlant(Fmi2Slave):
    author = "legsim"
    description = "legsim robot plant: MuJoCo, contact, motors, sensors, buses (joint torques in, bus readings out)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.config_path = Path(self.resources) / CONFIG_FILE
        _, cfg = load_config(str(self.config_path), [], None, None)
        layout = layout_of(cfg.robot.source)
        n = layout.n_joints
        self.tau, self.q, self.tau_ff = np.zeros(n), np.zeros(n), np.zeros(n)
        self.imu, self.trunk, self.force = np.zeros(6), np.zeros(7), np.zeros((len(layout.legs), 3))
        self.params = {k: float(_key(cfg, k)) for k in PARAMETERS if isinstance(_key(cfg, k), (int, float))}
        self.control_dt = cfg.sim.control_dt
        self.stop_time_s: float | None = None
        self.loop = None
        for j, name in enumerate(layout.joint_names):
            self._input(f"tau_{name}", self.tau, j)
            self._output(f"q_{name}", self.q, j)
            self._output(f"tau_ff_{name}", self.tau_ff, j)
        for i, name in enumerate([f"gyro_{a}" for a in AXES] + [f"accel_{a}" for a in AXES]):
            self._output(name, self.imu, i)
        for i, name in enumerate([f"trunk_{a}" for a in AXES] + [f"trunk_q{c}" for c in "wxyz"]):
            self._output(name, self.trunk, i)
        for f, leg in enumerate(layout.legs):
            for a, axis in enumerate(AXES):
                self.register_variable(Real(f"force_{leg}_{axis}", causality=Fmi2Causality.output,
                                            variability=Fmi2Variability.continuous,
                                            getter=lambda f=f, a=a: float(self.force[f, a])))  # fmt: skip
        for key in self.params:
            self.register_variable(Real(key, start=self.params[key], causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable, getter=lambda k=key: self.params[k],
                                        setter=lambda v, k=key: self.params.__setitem__(k, float(v))))  # fmt: skip

    def to_xml(self, model_options: dict | None = None):
        """pythonfmu's model description with the InitialUnknowns FMI 2.0 asks for: every output
        (their initial is "calculated": known after initialisation)."""
        root = super().to_xml(model_options or {})
        structure = root.find("ModelStructure")
        unknowns = SubElement(structure, "InitialUnknowns")
        for i, v in enumerate(self.vars.values()):
            if v.causality == Fmi2Causality.output:
                SubElement(unknowns, "Unknown", attrib={"index": str(i + 1)})
        return root

    def _input(self, name: str, array: np.ndarray, i: int) -> None:
        self.register_variable(Real(name, start=0.0, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                                    getter=lambda: float(array[i]), setter=lambda v: array.__setitem__(i, v)))  # fmt: skip

    def _output(self, name: str, array: np.ndarray, i: int) -> None:
        self.register_variable(Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                    getter=lambda: float(array[i])))  # fmt: skip

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None):
        self.stop_time_s = stop_time

    def exit_initialization_mode(self):
        """The plant of the config with the parameters as set, simulated to the experiment's stop
        time (else the scenario's sim.duration_s): standing pose, outputs at t = 0. The fall
        check is off: the plant goes on whatever the robot does."""
        sets = [f"{k}={v!r}" for k, v in self.params.items()]
        duration_s = None if self.stop_time_s is None else round(self.stop_time_s / self.control_dt) * self.control_dt
        _, cfg = load_config(str(self.config_path), sets, None, duration_s)
        rig = assemble(cfg)
        self.torques = external_torques(rig)
        self.torques.on_tick = self._on_tick
        self.loop = Loop(rig, np.random.default_rng(cfg.sim.seed))
        self.loop.fall_check = False
        self._read_outputs()

    def _on_tick(self, ref, fb, tau_ff) -> None:
        self.tau_ff[:] = tau_ff

    def do_step(self, current_time: float, step_size: float) -> bool:
        ticks = step_size / self.control_dt
        if not (step_size > 0 and abs(ticks - round(ticks)) < 1e-9):
            self.log(f"step {step_size!r} s: expected a positive multiple of sim.control_dt = {self.control_dt:g} s",
                     Fmi2Status.error)  # fmt: skip
            return False
        end_s = self.loop.n_steps * self.loop.dt
        if current_time + step_size > end_s + 1e-9:
            self.log(f"step to {current_time + step_size:g} s: past the stop time {end_s:g} s", Fmi2Status.error)
            return False
        if not np.all(np.isfinite(self.tau)):
            bad = int(np.flatnonzero(~np.isfinite(self.tau))[0])
            self.log(f"input {bad} (tau) is {self.tau[bad]!r}: expected finite joint torques [N*m]", Fmi2Status.error)
            return False
        self.torques.command[:] = self.tau
        end = self.loop.advance(current_time + step_size)
        self._read_outputs()
        if end is not None and end[0] == "diverged":
            self.log(f"the simulation diverged: {end[1]}", Fmi2Status.error)
            return False
        return True

    def _read_outputs(self) -> None:
        loop = self.loop
        delivered, truth = loop.robot.delivered, loop.truth
        self.q[:] = loop.state.q
        self.imu[:3], self.imu[3:] = delivered.gyro_b, delivered.accel_b
        self.trunk[:3], self.trunk[3:] = truth.base_pos_w, truth.base_quat
        per_foot = loop.plant.contact_force_w.reshape(len(self.force), -1, 3)
        self.force[:] = per_foot.sum(axis=1)
