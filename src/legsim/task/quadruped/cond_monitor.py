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


@dataclass(frozen=True)
class CondChange:
    """A leg crossing: leg index, its condition number then, and whether it is now above."""

    leg: int
    cond: float
    above: bool


class CondMonitor:
    """leg_dofs: (L, 3) indices of each leg's joints in the mass matrix's rows; threshold [-] > 1;
    release in (0, 1]: a leg above comes back below release·threshold."""

    def __init__(self, leg_dofs: np.ndarray, threshold: float, release: float):
        self.leg_dofs = np.asarray(leg_dofs, dtype=int)
        if not threshold > 1.0 or not 0.0 < release <= 1.0:
            raise ValueError(f"CondMonitor: need threshold > 1 and 0 < release <= 1, got {threshold}, {release}")
        self.threshold, self.release = float(threshold), float(release)
        legs = len(self.leg_dofs)
        self.cond = np.ones(legs)  # the latest cond(M_leg) per leg [-]
        self.above = np.zeros(legs, dtype=bool)
        self._rows = self.leg_dofs[:, :, None]
        self._cols = self.leg_dofs[:, None, :]

    def update(self, mass_matrix: np.ndarray) -> list[CondChange]:
        """mass_matrix (nv, nv): refresh ``cond`` and ``above``; returns the legs that crossed."""
        eig = np.linalg.eigvalsh(mass_matrix[self._rows, self._cols])  # (L, 3) ascending
        with np.errstate(divide="ignore"):
            self.cond[:] = np.where(eig[:, 0] > 0.0, eig[:, -1] / np.maximum(eig[:, 0], 1e-300), np.inf)
        rising = ~self.above & (self.cond > self.threshold)
        falling = self.above & (self.cond < self.release * self.threshold)
        self.above ^= rising | falling
        return [CondChange(int(leg), float(self.cond[leg]), bool(self.above[leg]))
                for leg in np.flatnonzero(rising | falling)]
