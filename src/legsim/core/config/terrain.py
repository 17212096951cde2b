"""The ``terrain`` table: the ground's shape (plane, stairs, rough) and its material pack.

Material packs are TOML files shipped in ``legsim/materials/`` (one per material, its sources in
a comment), selected by ``terrain.material``. Precedence of the contact parameters, highest
first: a ``contact.*`` key given explicitly (scenario file or ``--set``), then the material pack,
then the ``contact`` section's own defaults; the pack ``concrete`` (the default material) holds the
historic contact defaults. :func:`merge_material` merges them before validation, so the
``contact`` section's own checks (μd ≤ μs, ranges) apply to the merged values.

    [terrain]
    kind = "stairs"          # plane | stairs | rough
    material = "concrete"    # concrete | grass | ice | mud | rubber_mat | soft_ground
    [terrain.stairs]
    rise = 0.05

Material zones: ``terrain.patches = [{x = [2.0, 3.0], y = [-1, 1], material = "ice"}]`` gives the
contact points whose contact point lies in the rectangle that pack's law (the pack's keys over the
``contact`` section's defaults; explicit ``contact.*`` keys set the terrain's own material only).
"""

import tomllib
from importlib import resources
from typing import Literal

from pydantic import model_validator

from legsim.core.config.base import MAX_SEED, Bool, Int, Num, Section, field

CONTACT_KEYS = (
    "stiffness", "damping", "mu_static", "mu_dynamic", "tangential_stiffness", "tangential_damping",
    "transition_depth",
)


def material_names() -> tuple[str, ...]:
    """Names of the shipped material packs (file stems in legsim/materials/)."""
    folder = resources.files("legsim") / "materials"
    return tuple(sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml")))


MATERIALS = material_names()


def load_material(name: str) -> dict[str, float]:
    """The contact keys of material pack ``name`` (a subset of CONTACT_KEYS) [SI units]."""
    text = (resources.files("legsim") / "materials" / f"{name}.toml").read_text(encoding="utf-8")
    pack = tomllib.loads(text)
    return {key: float(pack[key]) for key in CONTACT_KEYS if key in pack}


def merge_material(raw):
    """The raw config (a dict, before validation) with the ``contact`` keys it does not give
    filled from the material pack ``terrain.material`` (default "concrete"). Anything that is not
    a plain dict (or an unknown material) passes through unchanged for validation to report."""
    if not isinstance(raw, dict):
        return raw
    terrain, contact = raw.get("terrain", {}), raw.get("contact", {})
    name = terrain.get("material", "concrete") if isinstance(terrain, dict) else getattr(terrain, "material", None)
    if not isinstance(contact, dict) or name not in MATERIALS:
        return raw
    return {**raw, "contact": {**load_material(name), **contact}}


class StairsConfig(Section):
    rise: Num = field(0.05, "m", "height of each step", gt=0, le=0.3)
    run: Num = field(0.30, "m", "tread length of each step (along +x)", gt=0.05, le=5)
    count: Int = field(5, "-", "number of steps up; a landing at count*rise follows", ge=1, le=100)
    start_x: Num = field(0.8, "m", "x of the first riser (the robot starts at x = 0)", ge=0.4, le=100)
    direction: Literal["up", "down"] = field("up", "-", "up: steps rise along +x; down: they fall along +x (from z = 0)")


MAX_GRID_CELLS = 4_000_000  # height-field samples: 2000 x 2000, 32 MB of float64 (the default grid has 79 000)


class RoughConfig(Section):
    amplitude: Num = field(0.02, "m", "peak |height| of the fractal ground", ge=0, le=0.2)
    wavelength: Num = field(0.5, "m", "lattice spacing of the coarsest octave", gt=0.05, le=10)
    octaves: Int = field(3, "-", "octaves of value noise, each half the wavelength and amplitude", ge=1, le=6)
    start_x: Num = field(0.6, "m", "flat before this x, blended in over one wavelength", ge=0, le=100)
    resolution: Num = field(0.02, "m", "grid spacing of the height field (ours and MuJoCo's)", gt=0.002, le=0.5)
    extent_x: tuple[Num, Num] = field((-1.5, 9.0), "m", "x range of the grid (edge heights hold beyond)")
    extent_y: tuple[Num, Num] = field((-1.5, 1.5), "m", "y range of the grid (edge heights hold beyond)")
    seed: Int = field(0, "-", "seed of the terrain's own numpy Generator (same seed, same ground)", ge=0, le=MAX_SEED)

    @model_validator(mode="after")
    def _extents(self):
        for name in ("extent_x", "extent_y"):
            low, high = getattr(self, name)
            if not high - low >= 2 * self.resolution:
                raise ValueError(f"terrain.rough.{name} = {[low, high]} must span at least two grid cells")
        cells = ((self.extent_x[1] - self.extent_x[0]) / self.resolution) * (
            (self.extent_y[1] - self.extent_y[0]) / self.resolution)
        if cells > MAX_GRID_CELLS:
            raise ValueError(f"terrain.rough.extent_x, extent_y and resolution give {cells:.3g} grid cells, more than "
                             f"{MAX_GRID_CELLS:.0e}: shrink the extents or raise the resolution")  # fmt: skip
        if self.wavelength < 2 * self.resolution * 2 ** (self.octaves - 1):
            raise ValueError(
                "terrain.rough.wavelength must be at least 2·resolution·2^(octaves−1) so the finest octave is sampled"
            )
        return self


class PatchConfig(Section):
    x: tuple[Num, Num] = field((2.0, 3.0), "m", "world x range [low, high] of the zone")
    y: tuple[Num, Num] = field((-1.0, 1.0), "m", "world y range [low, high] of the zone")
    material: Literal[MATERIALS] = field("ice", "-", "contact material pack of the zone (legsim/materials/*.toml)")

    @model_validator(mode="after")
    def _ranges(self):
        for name in ("x", "y"):
            low, high = getattr(self, name)
            if not low < high:
                raise ValueError(f"terrain.patches {name} = {[low, high]} must be [low, high] with low < high")
        return self


class TerrainConfig(Section):
    kind: Literal["plane", "stairs", "rough"] = field(
        "plane", "-", "ground shape: plane (inclined by slope_deg), stairs, rough (fractal height field)"
    )
    slope_deg: Num = field(0.0, "deg", "plane: incline; the ground rises along slope_azimuth_deg", ge=-45, le=45)
    slope_azimuth_deg: Num = field(0.0, "deg", "plane: direction the ground rises, 0 = +x, 90 = +y", ge=-360, le=360)
    material: Literal[MATERIALS] = field(
        "concrete", "-", "contact material pack (legsim/materials/*.toml); explicit contact.* keys override it"
    )
    perception: Bool = field(
        True, "-", "the planner knows the ground height under each foothold (a perfect terrain map); false: blind"
    )
    patches: tuple[PatchConfig, ...] = field(
        (), "-", "material zones, e.g. [{ x = [2.0, 3.0], y = [-1, 1], material = \"ice\" }] (the first holding a point wins)"
    )
    stairs: StairsConfig = StairsConfig()
    rough: RoughConfig = RoughConfig()
