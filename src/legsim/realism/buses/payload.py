"""What a bus message carries: the payload encoding of a real bus, value by value.

    "int16":   value = clip(round(x / scale), -32767, 32767) · scale   (round half to even)
               |error| ≤ scale/2 inside the range, clipped to ±32767·scale outside it
    "float32": value = float32(x), finite values beyond ±float32 max clipped to it (no inf)
    "none":    value = x (float64, as sent)

scale [unit of the value per count] is one number for every value of a message or one per value
(e.g. gyro and accelerometer on one SPI frame). A payload holding a non-finite value (NaN, ±inf)
cannot be a valid frame: :func:`encode_into` reports it and the channel treats it as corrupted.
"""

import numpy as np
from numba import njit

ENCODINGS = ("none", "float32", "int16")  # index = the code the kernels use
INT16_MAX = 32767  # symmetric range ±32767 (the code -32768 is not used)
FLOAT32_MAX = float(np.finfo(np.float32).max)


def encoding_code(name: str) -> int:
    """The kernel code of an encoding name ("none" 0, "float32" 1, "int16" 2)."""
    if name not in ENCODINGS:
        raise ValueError(f"payload encoding {name!r} unknown: allowed are {', '.join(ENCODINGS)}")
    return ENCODINGS.index(name)


def scale_vector(scale, n: int, name: str = "scale") -> np.ndarray:
    """A scalar or (n,) int16 scale as a fresh (n,) float array, every entry finite and > 0."""
    arr = np.asarray(scale, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != n):
        raise ValueError(f"{name}: expected one number or {n} (one per payload value), got shape {arr.shape}")
    if not np.all(np.isfinite(arr) & (arr > 0.0)):
        raise ValueError(f"{name} = {arr.tolist()} must be finite and > 0 (value per int16 count)")
    return np.broadcast_to(arr, (n,)).copy()


@njit(cache=True)
def encode_into(x, code, scale, out):
    """Encode-decode x (n,) into out (n,) as the receiver decodes it; code from encoding_code,
    scale (n,) for int16. Returns False (out untouched) if x holds a non-finite value."""
    for j in range(x.shape[0]):
        if not np.isfinite(x[j]):
            return False
    for j in range(x.shape[0]):
        if code == 2:
            out[j] = min(max(np.rint(x[j] / scale[j]), -INT16_MAX), INT16_MAX) * scale[j]
        elif code == 1:
            out[j] = np.float64(np.float32(min(max(x[j], -FLOAT32_MAX), FLOAT32_MAX)))
        else:
            out[j] = x[j]
    return True
