"""The loop that wires physics, task and control, and records what happened."""
