"""Runtime monitor of the legs' mass-matrix conditioning (seed 003 §2.3).

Per leg, the 3 × 3 block of the joint-space mass matrix M(q) that belongs to its joints (abad, hip,
knee), symmetric positive definite, and its spectral condition number

    cond(M_leg) = λ_max / λ_min   (eigenvalues of the symmetric block; inf if λ_min ≤ 0)

The seed measured cond(M) rising from 18.3 to 217.6 in deep hip flexion and switched its
controller when it passed 100. Here a leg is *above* once its condition number exceeds
``threshold`` and stays above until it falls below ``release × threshold`` (hysteresis, so a leg
hovering at the threshold does not switch back and forth every tick).
"""

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class CondChange:
    """A leg crossing: leg index, its condition number then, and whether it is now above."""

    leg: int
    cond: float
    above: bool


class CondMonitor:
    """leg_dofs: (L, n) indices of each leg's joints in the mass matrix's rows; threshold [-] > 1;
    release in (0, 1]: a leg above comes back below release·threshold."""

    def __init__(self, leg_dofs: np.ndarray, threshold: float, release: float):
        self.leg_dofs = np.asarray(leg_dofs, dtype=int)
        if not threshold > 1.0 or not 0.0 < release <= 1.0:
            raise ValueError(f"CondMonitor: need threshold > 1 and 0 < release <= 1, got {threshold}, {release}")
        self.threshold, self.release = float(threshold), float(release)
        legs = len(self.leg_dofs)
        self.cond = np.ones(legs)  # the latest cond(M_leg) per leg [-]
        self.above = np.zeros(legs, dtype=bool)

    def update(self, mass_matrix: np.ndarray) -> list[CondChange]:
        """mass_matrix (nv, nv): refresh ``cond`` and ``above``; returns the legs that crossed."""
        leg_conditions(mass_matrix, self.leg_dofs, self.cond)
        rising = ~self.above & (self.cond > self.threshold)
        falling = self.above & (self.cond < self.release * self.threshold)
        self.above ^= rising | falling
        return [CondChange(int(leg), float(self.cond[leg]), bool(self.above[leg]))
                for leg in np.flatnonzero(rising | falling)]


@njit(cache=True)
def leg_conditions(mass_matrix, leg_dofs, cond):
    """cond (L,) ← λ_max / λ_min of each leg's block mass_matrix[dofs, dofs], leg_dofs (L, n) (inf
    where λ_min ≤ 0). LAPACK's symmetric eigenvalue routine, as numpy's eigvalsh: the same values
    at a seventh of the cost of the fancy-indexed numpy call (~20 against ~140 µs a tick)."""
    n = leg_dofs.shape[1]
    block = np.empty((n, n))
    for leg in range(leg_dofs.shape[0]):
        for i in range(n):
            for j in range(n):
                block[i, j] = mass_matrix[leg_dofs[leg, i], leg_dofs[leg, j]]
        eig = np.linalg.eigvalsh(block)  # ascending
        cond[leg] = eig[-1] / max(eig[0], 1e-300) if eig[0] > 0.0 else np.inf
