"""Every fault kind on both robots: from the same seed, a run with the fault equals the run without
it up to the fault's start and differs after it, or the config is refused in one line naming what
the fault would act on (a fault that silently does nothing is the defect this guards against)."""

import numpy as np
import pytest

from legsim.app.scenarios import load_config
from legsim.core.config.faults import FAULT_KINDS
from legsim.core.errors import LegsimInputError
from legsim.sim.loop import run

TIMES = {"default": (0.8, 0.4, 1.4), "biped": (1.5, 0.5, 3.0)}  # fault start, duration, run [s]: while walking
TARGET = {"default": {"leg": "FL", "joint": "FL_knee"}, "biped": {"leg": "L", "joint": "L_knee"}}
MEASURABLE_RAD = 1e-4  # a joint angle this far from the run without the fault
SIZE = {"motor_weakening": 0.5, "can_loss": 0.5, "bus_delay_spike": 0.01, "overheating": 80.0}


def fault_table(kind: str, scenario: str) -> str:
    target, (at_s, duration_s, _) = TARGET[scenario], TIMES[scenario]
    extra = {"leg_failure": f'leg="{target["leg"]}"', "motor_weakening": f'leg="{target["leg"]}"',
             "overheating": f'leg="{target["leg"]}"', "encoder_dropout": f'joint="{target["joint"]}"',
             "push": "force_N=15.0, direction_deg=90.0"}.get(kind, "")
    value = f", value={SIZE[kind]}" if kind in SIZE else ""
    return f'faults=[{{at_s={at_s}, kind="{kind}", duration_s={duration_s}{value}{", " + extra if extra else ""}}}]'


@pytest.fixture(scope="module")
def baselines():
    return {scenario: run(load_config(scenario, [], 0, TIMES[scenario][2])[1], np.random.default_rng(0)).columns
            for scenario in TARGET}


@pytest.mark.parametrize("scenario", sorted(TARGET))
@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_every_fault_kind_acts_or_is_refused(kind, scenario, baselines):
    at_s, _, run_s = TIMES[scenario]
    try:
        _, cfg = load_config(scenario, [fault_table(kind, scenario)], 0, run_s)
    except LegsimInputError as err:  # the robot's realism has nothing the fault acts on
        assert (scenario, kind) == ("biped", "can_loss"), f"refused: {err}"
        assert "\n" not in str(err) and "buses.joint_state.enabled" in str(err)
        return
    faulted, clean = run(cfg, np.random.default_rng(0)).columns, baselines[scenario]
    n = min(len(clean["time_s"]), len(faulted["time_s"]))  # a fall ends the faulted run early
    t = clean["time_s"][:n]
    before, after = t < at_s - 1e-9, t >= at_s + 0.01
    same_before = all(np.array_equal(clean[name][:n][before], faulted[name][:n][before], equal_nan=True)
                      for name in clean)
    assert same_before, "the fault acted before it started"
    joints = [name.removesuffix("_q_rad") for name in clean if name.endswith("_q_rad") and "_meas" not in name]
    q_change = max(np.nanmax(np.abs(clean[f"{j}_q_rad"][:n][after] - faulted[f"{j}_q_rad"][:n][after])) for j in joints)
    assert q_change > MEASURABLE_RAD, f"a {kind} fault moved the {scenario} robot's joints by {q_change:.2e} rad only"
