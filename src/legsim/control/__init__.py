"""Control layer (numpy/scipy only): the joint controller zoo, filters, delay compensation and
supervisors, vectorised over joints. Every joint controller implements
:class:`~legsim.control.base.JointController` (``step(ref, fb, tau_ff)``)."""

from legsim.control.base import JointController, JointFeedback, JointReference
from legsim.control.delay import (
    ConstantVelocityPredictor,
    DelayCompensatedController,
    PhaseLead,
    SmithPredictor,
)
from legsim.control.eso import Ladrc, LinearEso, eso_gains
from legsim.control.feedforward import gravity_feedforward
from legsim.control.filters import SosFilter, butterworth_lowpass, notch
from legsim.control.fopid import FopidGains, FractionalPid
from legsim.control.fractional import (
    GrunwaldLetnikov,
    OustaloupOperator,
    gl_weights,
    oustaloup_zpk,
)
from legsim.control.numeric_fopid import Float32Fopid, QFopid
from legsim.control.numeric_pid import Float32Pid, QPid
from legsim.control.pid import JointPid, PidGains
from legsim.control.schedule import GainSchedule
from legsim.control.shaping import DeadBand, FirstOrderLag, RateLimiter, dead_band
from legsim.control.smc import JointSmc, SmcGains, TaskSmc, TaskSmcGains, reaching_time
from legsim.control.supervisor import HybridController, SafetyMonitor

__all__ = [
    "ConstantVelocityPredictor", "DeadBand", "DelayCompensatedController", "FirstOrderLag", "Float32Fopid", "Float32Pid", "FopidGains", "FractionalPid", "GainSchedule",
    "GrunwaldLetnikov", "HybridController", "JointController", "JointFeedback", "JointPid", "JointReference",
    "JointSmc", "Ladrc", "LinearEso", "OustaloupOperator", "PhaseLead", "PidGains", "QFopid", "QPid", "RateLimiter",
    "SafetyMonitor", "SmcGains", "SmithPredictor", "SosFilter", "TaskSmc",
    "TaskSmcGains", "butterworth_lowpass", "dead_band", "eso_gains", "gl_weights", "gravity_feedforward",
    "notch", "oustaloup_zpk", "reaching_time",
]
