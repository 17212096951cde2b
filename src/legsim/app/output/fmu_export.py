"""``legsim export fmu``: the robot plant of a scenario as an FMI 2.0 co-simulation FMU, built
with pythonfmu from app/output/fmu_plant.py and the scenario's resolved config.

The FMU runs its model in the Python that loads it (pythonfmu embeds the interpreter, or joins
the one of an importer written in Python such as fmpy): legsim must be installed there. It is
built offline."""

import shutil
import tempfile
from pathlib import Path

from legsim.core.config import Config
from legsim.core.config.io import to_toml
from legsim.core.errors import LegsimInputError
from legsim.core.optional import require


def export_fmu(cfg: Config, out: Path) -> Path:
    """Write the FMU of ``cfg``'s plant to ``out`` (.fmu; through a temporary file); returns it."""
    builder = require("pythonfmu.builder", "pythonfmu", "fmu", "legsim export fmu")
    from legsim.app.output import fmu_plant  # imports pythonfmu
    if out.suffix != ".fmu" or out.is_dir():
        raise LegsimInputError(f"--out {str(out)!r}: expected a file path ending in .fmu")
    with tempfile.TemporaryDirectory(prefix="legsim-fmu-") as folder:
        build = Path(folder)
        script = build / "legsim_plant.py"
        shutil.copy2(fmu_plant.__file__, script)
        config = build / fmu_plant.CONFIG_FILE
        config.write_text(to_toml(cfg), encoding="utf-8")
        built = builder.FmuBuilder.build_FMU(script, dest=build / "out.fmu", project_files=[config])
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            tmp = out.with_name(f".{out.name}.tmp")
            shutil.copyfile(built, tmp)
            return tmp.replace(out)
        except OSError as err:
            raise LegsimInputError(f"--out {str(out)!r}: cannot write ({err.strerror})") from None
