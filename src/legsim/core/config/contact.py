"""``contact``: the foot-ground contact law in physical units (Kelvin-Voigt normal force, static and
dynamic friction with a stiction anchor); ``terrain.material`` packs fill it (core/config/terrain.py)."""


from pydantic import model_validator

from legsim.core.config.base import (
    Num,
    Section,
    field,
)


class ContactConfig(Section):
    stiffness: Num = field(1.2e5, "N/m", "Kelvin-Voigt normal stiffness k", gt=0, le=1e8)
    damping: Num = field(1.2e3, "N*s/m", "Kelvin-Voigt normal damping c", ge=0, le=1e6)
    mu_static: Num = field(1.2, "-", "static (breakaway) friction coefficient", ge=0, le=5)
    mu_dynamic: Num = field(0.8, "-", "dynamic (sliding) friction coefficient", ge=0, le=5)
    tangential_stiffness: Num = field(1.2e5, "N/m", "stiction anchor spring stiffness", gt=0, le=1e8)
    tangential_damping: Num = field(1.2e3, "N*s/m", "stiction anchor spring damping", ge=0, le=1e6)
    stick_speed: Num = field(1e-3, "m/s", "sliding speed below which a foot may stick again", gt=0, le=1)
    transition_depth: Num = field(
        0.0, "m", "penetration over which the normal stiffness ramps in from 0 to k (0: at once)", ge=0, le=0.05
    )

    @model_validator(mode="after")
    def _friction_order(self):
        if self.mu_dynamic > self.mu_static:
            raise ValueError(
                f"contact.mu_dynamic = {self.mu_dynamic:g} must not exceed contact.mu_static = {self.mu_static:g}"
            )
        return self
