"""The lock-step bridge to an external controller (``legsim bridge``): the robot's CAN frames
(frames.py, described by ``legsim export dbc``) over ZeroMQ (server.py). docs/interfaces.md."""
