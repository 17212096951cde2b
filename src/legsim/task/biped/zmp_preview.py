"""ZMP preview control (Kajita et al., ICRA 2003) on the cart-table model.

The cost Σ Q (p_ref − p)² + R u² over an infinite horizon, with the ZMP reference known N steps
ahead, gives the control law (discrete Riccati equation P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + CᵀQC,
solved with scipy.linalg.solve_discrete_are):

    u_k = −K x_k + Σ_(j=1..N) f_j p_ref(k + j)
    K   = (R + BᵀPB)⁻¹ BᵀPA,    f_j = (R + BᵀPB)⁻¹ Bᵀ ((A − BK)ᵀ)^(j−1) CᵀQ

Both horizontal axes share the gains; the state is (2, 3): rows x, y, columns position [m],
velocity [m/s], acceleration [m/s²].
"""

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import solve_discrete_are

from legsim.task.biped.lipm import cart_table


@dataclass(frozen=True)
class PreviewGains:
    """K (3,) state feedback, f (N,) preview gains on p_ref(k+1..k+N), and the model A (3, 3),
    B (3,), C (3,) at step dt [s]."""

    K: np.ndarray
    f: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    dt: float

    @property
    def horizon(self) -> int:
        return len(self.f)


def preview_gains(dt: float, com_height_m: float, preview_s: float = 1.6, q: float = 1.0,
                  r: float = 1e-8) -> PreviewGains:
    """The LQ preview gains for a COM height z_c [m], step dt [s], preview horizon [s] and the
    weights q (ZMP error) and r (jerk). r = 1e-8 at dt = 10 ms tracks a step-wise ZMP reference
    within ~3 mm RMS (1e-6, Kajita's value at 5 ms, leaves ~13 mm at 10 ms)."""
    a, b, c = cart_table(dt, com_height_m)
    bm, cm = b.reshape(3, 1), c.reshape(1, 3)
    p = solve_discrete_are(a, bm, q * cm.T @ cm, np.array([[r]]))
    scale = 1.0 / (r + float((bm.T @ p @ bm)[0, 0]))
    k = scale * (bm.T @ p @ a).reshape(3)
    closed_t = (a - bm @ k.reshape(1, 3)).T
    n = int(round(preview_s / dt))
    f = np.empty(n)
    x = q * cm.T.reshape(3)  # ((A − BK)ᵀ)^(j−1) CᵀQ
    for j in range(n):
        f[j] = scale * float(b @ x)
        x = closed_t @ x
    return PreviewGains(k, f, a, b, c, dt)


def preview_step(gains: PreviewGains, state: np.ndarray, zmp_future: np.ndarray) -> np.ndarray:
    """Advance the cart-table state one step. state (2, 3) (x and y rows), zmp_future (N, 2)
    p_ref(k+1..k+N) [m]. Returns the new state (2, 3)."""
    return preview_kernel(gains.K, gains.f, gains.A, gains.B, state, zmp_future)


@njit(cache=True)
def preview_kernel(K, f, A, B, state, zmp_future):
    """preview_step on the gains' arrays K (3,), f (N,), A (3, 3), B (3,), as scalar loops (numba's
    ``@`` calls BLAS, ~1 µs a product at these sizes)."""
    out = np.empty((2, 3))
    for axis in range(2):
        u = 0.0  # jerk [m/s³]: −K x + Σ f_j p_ref(k + j)
        for j in range(f.shape[0]):
            u += f[j] * zmp_future[j, axis]
        for c in range(3):
            u -= K[c] * state[axis, c]
        for r in range(3):
            out[axis, r] = A[r, 0] * state[axis, 0] + A[r, 1] * state[axis, 1] + A[r, 2] * state[axis, 2] + B[r] * u
    return out


def zmp_of(gains: PreviewGains, state: np.ndarray) -> np.ndarray:
    """The cart-table ZMP (2,) [m] of a state (2, 3)."""
    return state @ gains.C
