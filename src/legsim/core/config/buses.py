"""Config of the robot's buses (top-level key ``buses``) and the rate relations of multi-rate parts.

Three channels between plant and controller (seed 002 §5.1), each a realism.bus.BusChannel:

    buses.imu          IMU → estimator, SPI: 0.3 ms; payload gyro_b (3) [rad/s], accel_b (3) [m/s²]
    buses.joint_state  joint encoders → controller: 0.3 ms (the seed reads the encoders over SPI;
                       1.2e-3 ± 2e-4 s models CAN feedback through the motor drivers); q (nj,) [rad]
    buses.command      controller → motor drivers, CAN: 1.2 ms ± 0.2 ms; tau_cmd (nj,) [N·m]

Loss defaults to 0 (a `can_loss` fault raises it, seed 002 §5.3: 10 %), lost data is held. Delays
quantise up to the physics step: a message sent at t is seen at the first step with time ≥ t + delay.

Jitter: uniform or clipped normal around delay_s (symmetric, within ±jitter_s), or "gamma": a
delay that is never negative and has a long upper tail, as measured on a loaded CAN bus (seed 003
§6.2: mean 4.3 ms, standard deviation 2.1 ms, worst case 12 ms, which no symmetric spread around
4.3 ms can give): Gamma with mean delay_s and standard deviation jitter_sd_s, cut at
delay_s + jitter_s (the scenario `slow_bus`).
"""

from typing import ClassVar, Literal

from pydantic import model_validator

from legsim.core.config.base import Bool, Num, Section, field


class BusConfig(Section):
    """One channel; the subclasses below set each channel's defaults."""

    key: ClassVar[str] = "buses.<channel>"
    payload_values: ClassVar[int | None] = None  # fixed payload length (None: the robot's joint count)

    enabled: Bool = field(True, "-", "model this bus; false: ideal (no delay, loss or quantisation)")
    delay_s: Num = field(0.0, "s", "mean transport delay", ge=0, le=1)
    jitter_s: Num = field(
        0.0, "s", "delay spread: delays lie in [delay - jitter, delay + jitter] (gamma: in [0, delay + jitter])",
        ge=0, le=1,
    )
    jitter_kind: Literal["uniform", "normal", "gamma"] = field(
        "uniform", "-",
        "jitter distribution: uniform on +-jitter; normal with sigma = jitter/3 clipped to +-jitter; "
        "gamma with mean delay_s and sd jitter_sd_s, cut at delay + jitter",
    )
    jitter_sd_s: Num = field(0.0, "s", "gamma jitter: standard deviation of the delay (other kinds: 0)", ge=0, le=1)
    loss_prob: Num = field(0.0, "-", "independent loss probability per message (Good state)", ge=0, le=1)
    burst_fraction: Num = field(
        0.0, "-", "Gilbert-Elliott: stationary share of messages sent in the Bad state; 0: no bursts", ge=0, lt=1
    )
    burst_mean_length: Num = field(5.0, "-", "Gilbert-Elliott: mean length of a Bad period, in messages", ge=1, le=1e6)
    burst_loss_prob: Num = field(1.0, "-", "loss probability per message in the Bad state", ge=0, le=1)
    policy: Literal["hold", "zero"] = field("hold", "-", "lost data: hold the last value, or output zeros")
    timeout_s: Num = field(0.0, "s", "policy zero: zeros after this long without a good message; 0: off", ge=0, le=10)
    encoding: Literal["int16", "float32", "none"] = field(
        "int16", "-", "payload: int16 counts x scale, float32, or float64 as sent"
    )
    scale: Num | tuple[Num, ...] = field(1.0, "-", "int16 resolution per count (one value, or one per payload value)")

    @model_validator(mode="after")
    def _consistent(self):
        self._check_jitter()
        if self.burst_fraction > self.burst_mean_length / (self.burst_mean_length + 1.0):
            raise ValueError(
                f"{self.key}.burst_fraction = {self.burst_fraction:g} needs bursts longer than "
                f"burst_mean_length = {self.burst_mean_length:g} messages: at most L/(L+1) = "
                f"{self.burst_mean_length / (self.burst_mean_length + 1.0):.4g}"
            )
        if self.timeout_s > 0 and self.policy != "zero":
            raise ValueError(f"{self.key}.timeout_s applies to policy = \"zero\" only (got policy = \"{self.policy}\")")
        scales = self.scale if isinstance(self.scale, tuple) else (self.scale,)
        if not scales or min(scales) <= 0:
            raise ValueError(f"{self.key}.scale = {list(scales)} must be > 0 (resolution per int16 count)")
        if isinstance(self.scale, tuple) and self.payload_values is not None and len(scales) != self.payload_values:
            raise ValueError(f"{self.key}.scale needs one number or {self.payload_values} (one per payload value)")
        return self

    def _check_jitter(self) -> None:
        if self.jitter_kind != "gamma":
            if self.jitter_sd_s > 0:
                raise ValueError(f'{self.key}.jitter_sd_s applies to jitter_kind = "gamma" only '
                                 f'(got jitter_kind = "{self.jitter_kind}")')
            if self.jitter_s > self.delay_s:
                raise ValueError(f"{self.key}.jitter_s = {self.jitter_s:g} s must not exceed delay_s = {self.delay_s:g} s")
        elif not (self.delay_s > 0 and self.jitter_sd_s > 0 and self.jitter_s > 0):
            raise ValueError(f'{self.key}: jitter_kind = "gamma" needs delay_s (the mean), jitter_sd_s (the standard '
                             f"deviation) and jitter_s (worst case - mean) > 0, got {self.delay_s:g}, "
                             f"{self.jitter_sd_s:g}, {self.jitter_s:g} s")


GYRO_SCALE = 1e-3  # [rad/s per count]: ±32.8 rad/s (±1880 deg/s) full scale
ACCEL_SCALE = 5e-3  # [m/s² per count]: ±164 m/s² (±16.7 g) full scale


class ImuBusConfig(BusConfig):
    key: ClassVar[str] = "buses.imu"
    payload_values: ClassVar[int | None] = 6

    delay_s: Num = field(3e-4, "s", "mean transport delay (SPI, seed 002 §5.1)", ge=0, le=1)
    scale: Num | tuple[Num, ...] = field(
        (GYRO_SCALE,) * 3 + (ACCEL_SCALE,) * 3, "-",
        "int16 resolution per count: gyro x, y, z [rad/s], accel x, y, z [m/s^2]",
    )


class JointStateBusConfig(BusConfig):
    key: ClassVar[str] = "buses.joint_state"

    delay_s: Num = field(3e-4, "s", "mean transport delay (encoders over SPI, seed 002 §5.1)", ge=0, le=1)
    scale: Num | tuple[Num, ...] = field(1e-4, "rad", "int16 resolution per count: +-3.28 rad full scale")


class CommandBusConfig(BusConfig):
    key: ClassVar[str] = "buses.command"

    delay_s: Num = field(1.2e-3, "s", "mean transport delay (CAN, seed 002 §5.1)", ge=0, le=1)
    jitter_s: Num = field(2e-4, "s", "delay spread (seed 002 §5.1: +-0.2 ms)", ge=0, le=1)
    scale: Num | tuple[Num, ...] = field(1e-3, "N*m", "int16 resolution per count: +-32.8 N*m full scale")


class BusesConfig(Section):
    enabled: Bool = field(True, "-", "model the buses; false: every bus ideal")
    imu: ImuBusConfig = ImuBusConfig()
    joint_state: JointStateBusConfig = JointStateBusConfig()
    command: CommandBusConfig = CommandBusConfig()
