"""Numpy-only foundations: leg layout, typed configuration, rotations, errors."""
