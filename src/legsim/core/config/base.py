"""Building blocks of the config schema: strict number types, fields with units, the frozen
Section base and shared validators. Every config table (core/config/ and the realism tables
in core/config_*.py) is built from these."""

from typing import Annotated

from pydantic import AllowInfNan, BaseModel, ConfigDict, Field, Strict

from legsim.core.errors import LegsimInputError

Num = Annotated[float, Strict(), AllowInfNan(False)]  # int or float, finite; no strings or bools
Int = Annotated[int, Strict()]
Bool = Annotated[bool, Strict()]
Range = tuple[Num, Num]

MAX_SEED = 2**63 - 1  # the result store's int64 columns and TOML integers hold no larger (numpy takes any)
MIN_LENGTH_M = 1e-3  # [m] shortest link, radius or box edge: below ~1e-7 m MuJoCo's compiler refuses the model
MIN_MASS_KG = 1e-3  # [kg] lightest body: its inertia must stay above MuJoCo's mjMINVAL (1e-15 kg*m^2)
MAX_PATH_CHARS, MAX_NAME_CHARS = 4096, 255  # Linux's PATH_MAX and NAME_MAX (macOS: 1024 and 255)


def field(default, unit: str, doc: str, **constraints):
    """A config field with a unit (printed by ``legsim config``) and numeric constraints."""
    return Field(default, description=doc, json_schema_extra={"unit": unit}, **constraints)


class Section(BaseModel):
    """Base of every config table: unknown keys are errors, values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def check_multiple(name: str, dt: float, base_name: str, base_dt: float) -> None:
    ratio = dt / base_dt
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
        raise ValueError(
            f"{name} = {dt:g} s must be a whole multiple of {base_name} = {base_dt:g} s "
            f"(e.g. {base_dt * max(1, round(ratio)):g})"
        )


def check_range(name: str, bounds: tuple[float, float]) -> None:
    if not bounds[0] < bounds[1]:
        raise ValueError(f"{name} = {list(bounds)} must be [low, high] with low < high")


def check_lengths(name: str, lengths: tuple[float, ...]) -> None:
    """A box's edge lengths [m] must all be at least MIN_LENGTH_M (the model compiler refuses tinier)."""
    if min(lengths) < MIN_LENGTH_M:
        raise ValueError(f"{name} = {list(lengths)} must be lengths >= {MIN_LENGTH_M:g} m")


def check_path(name: str, path: str) -> None:
    """A file or folder path the file system can look up: no NUL character, at most MAX_PATH_CHARS
    characters and MAX_NAME_CHARS per name (longer ones make every lookup an OSError)."""
    longest = max((len(part) for part in path.split("/")), default=0)
    if "\0" in path or len(path) > MAX_PATH_CHARS or longest > MAX_NAME_CHARS:
        raise ValueError(f"{name}: not a usable path ({len(path)} characters, longest name {longest}); paths have "
                         f"at most {MAX_PATH_CHARS} characters, {MAX_NAME_CHARS} per name, and no NUL")  # fmt: skip


def seed_range(first: int, count: int, option: str = "--seed") -> range:
    """The seeds first, first + 1, ..., first + count - 1 of a multi-seed command; each must be a
    valid sim.seed (0 .. MAX_SEED), else LegsimInputError naming ``option``."""
    last = first + count - 1
    allowed = f"a seed must lie in 0 .. {MAX_SEED} (2^63 - 1)"
    if not 0 <= first <= MAX_SEED:
        raise LegsimInputError(f"{option} {first}: {allowed}")
    if last > MAX_SEED:
        raise LegsimInputError(f"{option} {first} with {count} seeds: the last run's seed would be {last}; {allowed}")
    return range(first, last + 1)
