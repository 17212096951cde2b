"""The fault schedule: config validation per kind, start/end ticks, and the summary's record."""

import pytest

from legsim.core.config import Config
from legsim.core.config.io import build_config
from legsim.core.errors import LegsimInputError
from legsim.realism.faults import RECOVERY_WINDOW_S, FaultSchedule


def faults(*entries) -> tuple:
    return build_config({"faults": list(entries)}).faults


def test_faults_start_and_end_on_the_tick_that_contains_their_times():
    """A fault at 0.0105 s starts in the tick [0.010, 0.011); one lasting 0.0020 s from 0.020 s
    ends in the tick that contains 0.022 s. Ticks of 1 ms."""
    schedule = FaultSchedule(faults(
        {"at_s": 0.0105, "kind": "leg_failure", "leg": "RL"},
        {"at_s": 0.020, "kind": "can_loss", "value": 0.1, "duration_s": 0.002},
    ))
    started, ended = {}, {}
    for k in range(40):
        t = k * 1e-3
        starting, ending = schedule.changes(t, 1e-3)
        started |= {r.spec.kind: t for r in starting}
        ended |= {r.spec.kind: t for r in ending}
    assert started == {"leg_failure": pytest.approx(0.010), "can_loss": pytest.approx(0.020)}
    assert ended == {"can_loss": pytest.approx(0.022)}


def test_recovered_means_no_fall_within_the_window():
    schedule = FaultSchedule(faults({"at_s": 1.0, "kind": "imu_failure"}, {"at_s": 5.0, "kind": "sensor_freeze"}))
    for k in range(6000):
        schedule.changes(k * 1e-3, 1e-3)
    fell_at = 1.0 + RECOVERY_WINDOW_S - 0.5  # 3.5 s: within the first fault's window, before the second
    entries = schedule.summary(fell_at_s=fell_at, end_s=6.0)
    assert [e["kind"] for e in entries] == ["imu_failure", "sensor_freeze"]
    assert entries[0]["recovered"] is False and entries[0]["target"] == "IMU"
    assert entries[1]["recovered"] is True  # it started after the fall: the fall is not its doing
    assert FaultSchedule(faults({"at_s": 9.0, "kind": "imu_failure"})).summary(None, 5.0)[0]["recovered"] is None


@pytest.mark.parametrize("entry, says", [
    ({"at_s": 1.0, "kind": "leg_failure"}, "needs leg"),
    ({"at_s": 1.0, "kind": "can_loss"}, "loss probability"),
    ({"at_s": 1.0, "kind": "can_loss", "value": 1.5}, "[0, 1]"),
    ({"at_s": 1.0, "kind": "push", "force_N": 50.0}, "duration_s"),
    ({"at_s": 1.0, "kind": "leg_failure", "leg": "XX"}, "faults[0].leg = 'XX': the quadruped has the legs FL, FR, RL, RR"),
    ({"at_s": 1.0, "kind": "meteor"}, "faults.0.kind"),
])
def test_bad_faults_are_one_line_errors(entry, says):
    with pytest.raises(LegsimInputError) as info:
        build_config({"faults": [entry]})
    message = str(info.value)
    assert says in message and "\n" not in message


def test_no_faults_by_default():
    assert Config().faults == ()
