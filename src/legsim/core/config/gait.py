"""``gait`` (the quadruped's step pattern and posture) and ``command`` (the velocity command)."""

from typing import Literal

from legsim.core.config.base import (
    Bool,
    Num,
    Section,
    field,
)


class GaitConfig(Section):
    kind: Literal["trot", "stand"] = field("trot", "-", "trot (diagonal pairs in phase) or stand (all feet down)")
    step_frequency_hz: Num = field(2.5, "Hz", "gait cycles per second", gt=0, le=10)
    duty_factor: Num = field(0.5, "-", "stance fraction of the cycle", gt=0.2, lt=0.95)
    step_height: Num = field(0.06, "m", "swing apex above the lift-off height", ge=0, le=0.5)
    body_height: Num = field(0.27, "m", "commanded trunk centre height above the ground", gt=0, le=2)
    stance_width: Num = field(0.0, "m", "extra lateral foot offset outward from the hip", ge=-0.2, le=0.5)
    raibert_gain: Num = field(0.03, "s", "velocity feedback in foot placement, k in k*(v - v_cmd)", ge=0, le=1)
    max_step_length: Num = field(0.16, "m", "bound on the foot-placement offset from the hip", gt=0, le=1)
    body_attitude: Literal["level", "terrain"] = field(
        "terrain", "-", "trunk attitude target on a slope: terrain (parallel to the estimated ground plane) or level"
    )
    slip_reflex: Bool = field(
        False, "-", "respond to slipping stance feet: slower, wider stance, re-anchored feet (the flags are logged either way)"
    )
    contact_events: Bool = field(
        False, "-", "foot forces move stance/swing switches: early touchdown, late foot reaches down, lift-off waits"
    )
    ground_filter_s: Num = field(0.3, "s", "time constant of the ground-plane estimate from the stance feet", ge=0, le=10)


class CommandConfig(Section):
    vx: Num = field(0.5, "m/s", "forward velocity command (heading frame)", ge=-3, le=3)
    vy: Num = field(0.0, "m/s", "lateral velocity command (heading frame)", ge=-3, le=3)
    yaw_rate: Num = field(0.0, "rad/s", "yaw rate command", ge=-5, le=5)
    ramp_s: Num = field(1.0, "s", "time to ramp the command up from zero", ge=0, le=60)
