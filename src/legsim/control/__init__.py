"""Control layer (numpy only): joint controllers and feed-forward terms, vectorised over joints."""

from legsim.control.feedforward import gravity_feedforward
from legsim.control.pid import JointPid, PidGains

__all__ = ["JointPid", "PidGains", "gravity_feedforward"]
