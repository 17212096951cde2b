"""The run configuration: every key, its default, its unit and its allowed range.

A scenario TOML file and ``--set dotted.key=value`` overrides are validated into a frozen
:class:`Config`. Each field carries its unit in ``json_schema_extra["unit"]`` so that
``legsim config`` can print it as a comment. Defaults are the seeds' values where they give one
(contact: seed 000 §3.1.2; rates: seed 001 §6.2) and a ~12 kg quadruped otherwise.
"""


import numpy as np
from pydantic import model_validator

from legsim.core.config.actuator import ActuatorConfig
from legsim.core.config.base import (
    Section,
    field,
)
from legsim.core.config.biped import BipedConfig
from legsim.core.config.buses import BusesConfig
from legsim.core.config.contact import ContactConfig
from legsim.core.config.control import ControlConfig, controllers_for, per_kind_values
from legsim.core.config.estimation import EstimationConfig, check_estimator_rate
from legsim.core.config.fault_draws import random_faults
from legsim.core.config.faults import FaultConfig, RandomFaultsConfig, check_fault_target, fault_inapplicable
from legsim.core.config.gait import CommandConfig, GaitConfig
from legsim.core.config.monitor import CondMonitorConfig
from legsim.core.config.motor import MotorConfig
from legsim.core.config.robot import RobotConfig
from legsim.core.config.robot_file import RobotFileConfig
from legsim.core.config.sensors import SensorsConfig, check_sensor_rates
from legsim.core.config.sim import FallConfig, SimConfig
from legsim.core.config.terrain import TerrainConfig, merge_material
from legsim.core.layout import layout_of, per_kind_message


class Config(Section):
    description: str = field("", "-", "one-line description of the scenario")
    sim: SimConfig = SimConfig()
    robot: RobotConfig = RobotConfig()
    robot_file: RobotFileConfig = RobotFileConfig()
    contact: ContactConfig = ContactConfig()
    terrain: TerrainConfig = TerrainConfig()
    motor: MotorConfig = MotorConfig()
    control: ControlConfig = ControlConfig()
    gait: GaitConfig = GaitConfig()
    command: CommandConfig = CommandConfig()
    fall: FallConfig = FallConfig()
    actuator: ActuatorConfig = ActuatorConfig()
    sensors: SensorsConfig = SensorsConfig()
    buses: BusesConfig = BusesConfig()
    estimation: EstimationConfig = EstimationConfig()
    cond_monitor: CondMonitorConfig = CondMonitorConfig()
    biped: BipedConfig = BipedConfig()
    faults: tuple[FaultConfig, ...] = field((), "-", "scheduled faults and pushes, e.g. [{ at_s = 3.0, kind = \"leg_failure\", leg = \"RL\" }]")
    faults_random: RandomFaultsConfig = RandomFaultsConfig()

    def scheduled_faults(self) -> tuple[FaultConfig, ...]:
        """``faults`` and the ``faults_random`` draws of this run's seed (core/config/fault_draws.py), by start time."""
        drawn = random_faults(self.faults_random, self.sim.seed, self.sim.duration_s, layout_of(self.robot.source))
        return tuple(sorted(self.faults + tuple(FaultConfig.model_validate(f) for f in drawn), key=lambda f: f.at_s))

    @model_validator(mode="before")
    @classmethod
    def _material(cls, raw):
        """terrain.material fills the contact keys not given explicitly (config_terrain)."""
        return merge_material(raw)

    @model_validator(mode="after")
    def _fits_the_robot(self):
        """Per-kind values, fault targets and controllers that the robot's layout has."""
        layout = layout_of(self.robot.source)
        for key, values in per_kind_values(self.control):
            if isinstance(values, tuple) and len(values) != len(layout.joint_kinds):
                raise ValueError(per_kind_message(layout, key, values))
        for i, fault in enumerate(self.faults):
            check_fault_target(fault, layout, f"faults[{i}]")
            why = fault_inapplicable(fault.kind, self)
            if why:
                raise ValueError(f"faults[{i}]: a {fault.kind} fault {why}")
        for kind in self.faults_random.kinds if self.faults_random.per_minute > 0 else ():
            why = fault_inapplicable(kind, self)
            if why:
                raise ValueError(f"faults_random.kinds: a {kind} fault {why}")
        joint_controllers = {self.control.joint}
        if self.control.joint == "hybrid":
            joint_controllers |= {self.control.hybrid.walking, self.control.hybrid.standing}
        refused = sorted(joint_controllers - set(controllers_for(layout)))
        if refused:
            raise ValueError(f"control.joint: {', '.join(refused)} acts on the quadruped's foot positions; the "
                             f"{layout.name} takes {', '.join(controllers_for(layout))}")
        return self

    @model_validator(mode="after")
    def _realism_rates(self):
        check_sensor_rates(self.sensors, self.sim.physics_dt)
        check_estimator_rate(self.estimation, self.sim.physics_dt)
        return self

    @model_validator(mode="after")
    def _filters_below_nyquist(self):
        nyquist_hz = 0.5 / self.sim.control_dt
        c = self.control
        for key, freq_hz in (
            ("control.pid.derivative_filter_hz", c.pid.derivative_filter_hz),
            ("control.fopid.derivative_filter_hz", c.fopid.derivative_filter_hz),
        ):
            if freq_hz is not None and freq_hz >= nyquist_hz:
                raise ValueError(
                    f"{key} = {freq_hz:g} Hz must be below the Nyquist frequency {nyquist_hz:g} Hz of sim.control_dt"
                )
        band_top = c.fopid.oustaloup_band_rad_s[1]
        if c.fopid.method == "oustaloup" and band_top >= np.pi / self.sim.control_dt:
            raise ValueError(
                f"control.fopid.oustaloup_band_rad_s upper edge {band_top:g} rad/s must be below "
                f"pi/sim.control_dt = {np.pi / self.sim.control_dt:g} rad/s"
            )
        return self

    @model_validator(mode="after")
    def _body_height_reachable(self):
        leg_reach = self.robot.thigh_length + self.robot.shank_length
        if self.gait.body_height >= leg_reach + self.robot.foot_radius:
            raise ValueError(
                f"gait.body_height = {self.gait.body_height:g} m must be below the leg reach "
                f"{leg_reach + self.robot.foot_radius:g} m (thigh + shank + foot radius)"
            )
        return self

    @model_validator(mode="after")
    def _backlash_compensation_needs_its_gear(self):
        if self.control.backlash_compensation and not (
            self.actuator.backlash.enabled and self.sensors.encoder.enabled and self.sensors.encoder.side == "motor"
        ):
            raise ValueError(
                "control.backlash_compensation = true needs actuator.backlash.enabled = true and motor-side "
                'encoders (sensors.encoder.enabled = true, sensors.encoder.side = "motor")'
            )
        return self
