"""Task layer (numpy only): gait phase, foot trajectories, foot placement, leg IK/FK, planner."""
