"""``sim`` (rates, duration, seed) and ``fall`` (when a run counts as fallen): the run itself."""


from pydantic import model_validator

from legsim.core.config.base import (
    MAX_SEED,
    Bool,
    Int,
    Num,
    Section,
    check_multiple,
    field,
)

MIN_PHYSICS_DT_S = 1e-5  # [s] 100 000 steps per simulated second
MAX_PHYSICS_STEPS = 10**8  # physics steps of one run: hours of wall time at tens of thousands of steps per second
MAX_LOG_ROWS = 2_000_000  # logged rows of one run: ~180 float64 columns each, about 3 GB held in memory


class SimConfig(Section):
    duration_s: Num = field(10.0, "s", "simulated time", gt=0, le=3600)
    physics_dt: Num = field(
        0.001, "s", "physics step (MuJoCo + contact layer + motors)", ge=MIN_PHYSICS_DT_S, le=0.005
    )
    control_dt: Num = field(0.001, "s", "joint controller period (1 kHz, seed 001 §6.2)", gt=0, le=0.1)
    planner_dt: Num = field(0.01, "s", "gait planner period (100 Hz, seed 001 §6.2)", gt=0, le=0.5)
    log_dt: Num = field(0.005, "s", "time-series logging period (200 Hz)", gt=0, le=1.0)
    seed: Int = field(0, "-", "seed of the run's numpy Generator", ge=0, le=MAX_SEED)

    @model_validator(mode="after")
    def _rates_divide(self):
        check_multiple("sim.control_dt", self.control_dt, "sim.physics_dt", self.physics_dt)
        check_multiple("sim.planner_dt", self.planner_dt, "sim.control_dt", self.control_dt)
        check_multiple("sim.log_dt", self.log_dt, "sim.physics_dt", self.physics_dt)
        check_multiple("sim.duration_s", self.duration_s, "sim.physics_dt", self.physics_dt)
        return self

    @model_validator(mode="after")
    def _run_fits(self):
        steps, rows = round(self.duration_s / self.physics_dt), round(self.duration_s / self.log_dt)
        if steps > MAX_PHYSICS_STEPS:
            raise ValueError(
                f"sim.duration_s / sim.physics_dt = {self.duration_s:g} s / {self.physics_dt:g} s = {steps:.3g} "
                f"physics steps, more than {MAX_PHYSICS_STEPS:.0e}: shorten the run or raise sim.physics_dt"
            )
        if rows > MAX_LOG_ROWS:
            raise ValueError(
                f"sim.duration_s / sim.log_dt = {self.duration_s:g} s / {self.log_dt:g} s = {rows:.3g} logged rows, "
                f"more than {MAX_LOG_ROWS:.0e} (about 3 GB): shorten the run or raise sim.log_dt"
            )
        return self


class FallConfig(Section):
    enabled: Bool = field(True, "-", "stop the run when the robot falls")
    tilt_deg: Num = field(45.0, "deg", "trunk tilt from the ground normal beyond this counts as a fall", gt=0, le=180)
    min_height: Num = field(0.10, "m", "trunk centre below this height above ground counts as a fall", ge=0)
