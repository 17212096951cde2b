"""ExportSpec -> C source text, through the Jinja2 templates of templates/ (package data).

The numbers are written so that the compiler reads back exactly the value legsim holds: float64
as Python's shortest round-trip repr, float32 as the float32 nearest to it (numpy's rounding, the
one a float32 model applies) with an ``f`` suffix, so float32 code has no double constant to
promote. ±inf is ``(legsim_real_t)INFINITY``.
"""

import hashlib
import math
from dataclasses import dataclass

import jinja2
import numpy as np

from legsim import __version__
from legsim.control.codegen.describe import ExportSpec, Field

REAL_TYPES = {"float64": "double", "float32": "float", "q15": "double", "q31": "double"}  # Q: the interface's type
Q_WORDS = {"q15": (16, "int16_t"), "q31": (32, "int32_t")}
C_TYPES = {"real": "legsim_real_t", "int64": "int64_t", "int32": "int32_t", "int16": "int16_t", "uint8": "uint8_t"}
LAW_MODULES = {"pid": "pid.py", "fopid_gl": "fopid.py", "fopid_oustaloup": "fopid.py", "smc": "smc.py", "adrc": "eso.py",
               "pid_q": "numeric_pid.py", "fopid_q": "numeric_fopid.py"}
HEADER, SOURCE = "legsim_ctrl.h", "legsim_ctrl.c"


@dataclass(frozen=True)
class GeneratedLibrary:
    """The generated files (name -> text), the spec they came from and the numeric format."""

    files: dict[str, str]
    spec: ExportSpec
    numeric: str

    @property
    def digest(self) -> str:
        """sha256 of the generated text (the compile cache's key, with the compiler and flags)."""
        sha = hashlib.sha256()
        for name in sorted(self.files):
            sha.update(name.encode() + b"\0" + self.files[name].encode() + b"\0")
        return sha.hexdigest()

    def declarations(self) -> str:
        """The header's typedefs and prototypes alone (what cffi's cdef reads)."""
        return _environment(self.numeric).get_template("declarations.h.j2").render(_context(self.spec, self.numeric, ""))


def render(spec: ExportSpec, numeric: str, origin: str = "a legsim scenario") -> GeneratedLibrary:
    """The C99 library of ``spec`` in ``numeric`` ('float64' | 'float32' | 'q15' | 'q31'): legsim_ctrl.h and
    legsim_ctrl.c. ``origin`` names the scenario in the files' comments."""
    env = _environment(numeric)
    context = _context(spec, numeric, origin)
    files = {HEADER: env.get_template("legsim_ctrl.h.j2").render(context),
             SOURCE: env.get_template("legsim_ctrl.c.j2").render(context)}
    return GeneratedLibrary(files, spec, numeric)


def _context(spec: ExportSpec, numeric: str, origin: str) -> dict:
    f32 = numeric == "float32"
    return {
        "spec": spec, "n": spec.n, "numeric": numeric, "real": REAL_TYPES[numeric], "origin": origin,
        "version": __version__, "dt": repr(spec.dt), "rate_hz": f"{1.0 / spec.dt:g}",
        "law_template": f"law_{spec.law}.c.j2", "source_module": LAW_MODULES[spec.law],
        "sections": any(f.name.endswith("_sos") for f in spec.params),
        "fabs": "fabsf" if f32 else "fabs", "copysign": "copysignf" if f32 else "copysign",
        "qbits": Q_WORDS.get(numeric, (0, ""))[0], "qword": Q_WORDS.get(numeric, (0, ""))[1],
        "q_add": spec.law == "pid_q" and _param(spec, "anti_windup") != 2,  # only the PID's integrator adds
    }


def _environment(numeric: str) -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.PackageLoader("legsim.control.codegen", "templates"),
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
                             trim_blocks=False, lstrip_blocks=False, autoescape=False)
    f32 = numeric == "float32"
    env.filters.update(
        ctype=lambda f: C_TYPES[f.ctype], dims=lambda f: "".join(f"[{d}]" for d in f.shape),
        c=lambda text: text + "f" if f32 else text,
        initializer=lambda f: f".{f.name} = {_values(f, f32)}",
        param=lambda spec, name: _field(spec.params, name).value.item(),
        has=lambda spec, name: any(f.name == name for f in spec.params),
        rows=lambda spec, name: _field(spec.params, name).shape[0],
        state_rows=lambda spec, name: _field(spec.state, name).shape[0],
    )
    return env


def _param(spec: ExportSpec, name: str):
    return next((f.value.item() for f in spec.params if f.name == name), None)


def _field(fields: list[Field], name: str) -> Field:
    return next(f for f in fields if f.name == name)


def _values(f: Field, f32: bool) -> str:
    """A C initializer of the field's numbers: nested braces for arrays."""
    def literal(x) -> str:
        if f.ctype == "int64":
            return f"INT64_C({int(x)})"
        if f.ctype != "real":
            return f"{int(x)}" + ("u" if f.ctype == "uint8" else "")
        x = float(np.float32(x)) if f32 else float(x)
        if math.isinf(x):
            return "(legsim_real_t)INFINITY" if x > 0 else "-(legsim_real_t)INFINITY"
        if math.isnan(x):
            raise ValueError(f"parameter {f.name} is NaN: nothing to export")
        return repr(x) + ("f" if f32 else "")

    def nested(array) -> str:
        if array.ndim == 0:
            return literal(array.item())
        return "{" + ", ".join(nested(a) for a in array) + "}"

    return nested(np.asarray(f.value))
