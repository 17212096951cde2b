"""The run configuration as one package: every key, its default, its unit and its allowed range.

One module per table of the config: sim (rates, fall), robot, robot_file, biped, contact, terrain,
motor, actuator, sensors, buses, estimation, control, gait (and command), monitor, faults; base
holds the field helpers, io the TOML reading, ``--set`` parsing and errors, root the whole
:class:`Config` with its cross-table checks (re-exported here).
"""

from legsim.core.config.root import Config

__all__ = ["Config"]
