"""Physical constants shared by every layer."""

GRAVITY = 9.81  # standard gravity [m/s²], along -z of the world
