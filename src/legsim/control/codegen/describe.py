"""What the C export needs of a built joint controller: its resolved numbers, as plain fields.

:func:`describe` reads the controller objects legsim runs (control/pid.py, fopid.py, smc.py,
eso.py inside supervisor.py's SafetyMonitor) and returns an :class:`ExportSpec`: the law's name,
the parameter fields (every derived coefficient as the Python kernel holds it: filter sections,
GL taps, ESO matrices, γ·dt ...) and the state fields the generated code keeps. The templates
(templates/*.j2) turn a spec into C; nothing is recomputed there, so the C and the Python model
run on the same numbers.

What cannot be exported is an :class:`ExportRefused` naming what is allowed.
"""

from dataclasses import dataclass, field

import numpy as np

from legsim.control.base import JointController
from legsim.control.eso import Ladrc
from legsim.control.fopid import FractionalPid
from legsim.control.pid import ANTI_WINDUP_BACK_CALCULATION, DERIVATIVE_ON_ERROR, JointPid
from legsim.control.smc import JointSmc
from legsim.control.supervisor import SafetyMonitor
from legsim.core.config.control import C_EXPORTABLE
from legsim.core.errors import LegsimInputError

NUMERIC_FORMATS = ("float64", "float32", "q15", "q31")
FLOAT_FORMATS = ("float64", "float32")
EXPORTABLE = {"pid": JointPid, "smc": JointSmc, "adrc": Ladrc, "fopid": FractionalPid}  # core/config/control.py C_EXPORTABLE
FIXED_POINT_LAWS: tuple[str, ...] = ()  # laws with Q15/Q31 templates (none yet: docs/deploy.md)


if tuple(EXPORTABLE) != C_EXPORTABLE:
    raise RuntimeError(f"control/codegen/describe.py EXPORTABLE {tuple(EXPORTABLE)} != core/config/control.py C_EXPORTABLE")


class ExportRefused(LegsimInputError):
    """The controller (or the numeric format asked for) has no C export: one line saying what has."""


@dataclass(frozen=True)
class Field:
    """One struct member: ``ctype`` 'real' (legsim_real_t), 'int32' or 'uint8'; ``shape`` () or
    the C array dimensions; ``value`` the parameter's numbers (None for state)."""

    name: str
    ctype: str
    shape: tuple[int, ...] = ()
    value: object = None


@dataclass
class ExportSpec:
    """A controller as the templates take it: law 'pid' | 'fopid_gl' | 'fopid_oustaloup' | 'smc' |
    'adrc'; n joints; dt [s]; params and state (Fields); uses_mass_matrix (the inputs carry the
    (n, n) joint block of M); safety (the SafetyMonitor's bounds and trip rule are params);
    summary: the parameters for the report (controller.parameters())."""

    law: str
    n: int
    dt: float
    params: list[Field] = field(default_factory=list)
    state: list[Field] = field(default_factory=list)
    uses_mass_matrix: bool = False
    safety: bool = False
    summary: dict = field(default_factory=dict)

    def param(self, name: str, value, ctype: str = "real") -> None:
        array = np.asarray(value)
        self.params.append(Field(name, ctype, array.shape, array))

    def keep(self, name: str, shape: tuple[int, ...] = (), ctype: str = "real") -> None:
        self.state.append(Field(name, ctype, tuple(shape)))


def describe(controller: JointController, numeric: str = "float64") -> ExportSpec:
    """The ExportSpec of ``controller`` (a SafetyMonitor around one of EXPORTABLE's classes, or one
    of them bare) in ``numeric`` (one of NUMERIC_FORMATS); ExportRefused otherwise."""
    if numeric not in NUMERIC_FORMATS:
        raise ExportRefused(f"numeric format {numeric!r}: expected one of {', '.join(NUMERIC_FORMATS)}")
    monitor = controller if isinstance(controller, SafetyMonitor) else None
    inner = monitor.inner if monitor is not None else controller
    builder = _BUILDERS.get(type(inner))
    if builder is None:
        raise ExportRefused(f"{_name_of(inner)} has no C export; exportable: control.joint = "
                            f"{' | '.join(EXPORTABLE)} with control.delay_compensation = \"none\"")
    spec = builder(inner)
    if numeric not in FLOAT_FORMATS and spec.law not in FIXED_POINT_LAWS:
        allowed = ", ".join(FLOAT_FORMATS) if not FIXED_POINT_LAWS else ", ".join(FLOAT_FORMATS) + \
            f" (and q15, q31 for {', '.join(FIXED_POINT_LAWS)})"
        raise ExportRefused(f"--numeric {numeric}: the {spec.law} export supports {allowed}")
    spec.summary = inner.parameters()
    if monitor is not None:
        _describe_safety(monitor, spec)
    return spec


def _name_of(controller: JointController) -> str:
    names = {"HybridController": "control.joint = hybrid", "TaskSmc": "control.joint = task_smc",
             "DelayCompensatedController": "control.delay_compensation other than none"}
    return names.get(type(controller).__name__, type(controller).__name__)


def _describe_pid(pid: JointPid) -> ExportSpec:
    if pid.schedule is not None:
        raise ExportRefused("control.pid.schedule.enabled = true has no C export; export the PID without the gain schedule")
    law, n = pid._law, pid.n
    spec = ExportSpec("pid", n, pid.dt)
    for row, name in enumerate(("kp", "ki", "kd")):
        spec.param(name, law.gains[row])
    spec.param("torque_limit", law.torque_limit)
    spec.param("dt", law.dt)
    spec.param("integral_limit", law.integral_limit)
    spec.param("back_calculation_gain", law.back_calculation_gain)
    spec.param("separation_rad", law.separation_rad)
    spec.param("reference_weight", 1.0 if law.derivative_on == DERIVATIVE_ON_ERROR else 0.0)
    spec.param("anti_windup", law.anti_windup, "int32")
    sos = np.zeros((0, 6)) if pid.rate_filter is None else pid.rate_filter.sos
    _describe_sections(spec, "rate", sos, n)
    spec.keep("integral", (n,))
    spec.keep("integrating", (n,), "uint8")
    spec.keep("torque", (n,))
    return spec


def _describe_sections(spec: ExportSpec, prefix: str, sos: np.ndarray, n: int) -> None:
    """Biquads (S, 6) rows b0 b1 b2 1 a1 a2 as ``<prefix>_sos`` and their state (S, 2, n)."""
    if len(sos):
        spec.param(f"{prefix}_sos", sos)
        spec.keep(f"{prefix}_state", (len(sos), 2, n))


def _describe_fopid(fopid: FractionalPid) -> ExportSpec:
    law, n, ops = fopid._law, fopid.n, fopid._operators
    gl = fopid.gains.method == "grunwald_letnikov"
    spec = ExportSpec("fopid_gl" if gl else "fopid_oustaloup", n, fopid.dt)
    for name in ("kp", "ki", "kd", "torque_limit"):
        spec.param(name, getattr(law, name))
    spec.param("filter_pole", law.filter_pole)
    spec.param("integral_limit", law.integral_limit)
    spec.param("back_calculation_gain", law.back_calculation_gain)
    spec.param("reference_weight", 1.0 if law.derivative_on == DERIVATIVE_ON_ERROR else 0.0)
    spec.param("back_calculation", int(law.anti_windup == ANTI_WINDUP_BACK_CALCULATION), "int32")
    if gl:
        spec.param("d_coeffs", ops.d_coeffs)
        spec.param("i_coeffs", ops.i_coeffs)
        terms = len(ops.d_coeffs)
        spec.keep("d_history", (terms, n))
        spec.keep("i_history", (terms, n))
        spec.keep("d_head", (), "int32")
        spec.keep("i_head", (), "int32")
    else:
        _describe_sections(spec, "d", ops.d_sos, n)
        _describe_sections(spec, "i", ops.i_sos, n)
        spec.param("i_feedthrough", ops.i_feedthrough)
    for name in ("d_filtered", "windup", "integral_term"):
        spec.keep(name, (n,))
    return spec


def _describe_smc(smc: JointSmc) -> ExportSpec:
    law, n = smc._law, smc.n
    spec = ExportSpec("smc", n, smc.dt, uses_mass_matrix=True)
    spec.param("lam", law.lam)
    spec.param("k1", law.k1)
    spec.param("torque_limit", law.torque_limit)
    spec.param("k2_initial", smc.switching_gain.copy())
    for name in ("boundary_layer", "max_step", "gamma_dt", "k2_min", "k2_max"):
        spec.param(name, getattr(law, name))
    spec.param("adaptive", int(law.adaptive), "int32")
    for name in ("k2", "surface", "switching"):
        spec.keep(name, (n,))
    spec.keep("accel", (2, n))
    return spec


def _describe_adrc(adrc: Ladrc) -> ExportSpec:
    law, eso, n = adrc._law, adrc.observer, adrc.n
    spec = ExportSpec("adrc", n, adrc.dt)
    spec.param("kp", law.kp)
    spec.param("kd", law.kd)
    spec.param("torque_limit", law.torque_limit)
    spec.param("b0", eso.b0)
    spec.param("phi", eso.phi)
    spec.param("input_gain", eso.input_gain)
    spec.param("correction_gain", eso.correction_gain)
    spec.keep("z", (3, n))
    spec.keep("eso_input", (adrc.input_delay_steps + 1, n))
    spec.keep("started", (), "uint8")
    return spec


def _describe_safety(monitor: SafetyMonitor, spec: ExportSpec) -> None:
    """The monitor's bounds (4, n: lower, upper, qd_max, torque_trip; ±inf: unchecked) start the
    state's ``bounds`` (``ignore`` clears a joint there), the trip count and the damping gain."""
    spec.safety = True
    spec.param("safety_bounds", monitor._bounds)
    spec.param("k_damp", monitor.k_damp)
    spec.param("damping_limit", monitor.torque_limit)
    spec.param("trip_after_steps", monitor.trip_after_steps, "int32")
    spec.keep("bounds", monitor._bounds.shape)
    spec.keep("inner_torque", (spec.n,))
    spec.keep("tripped", (), "uint8")
    spec.keep("consecutive", (), "int32")
    for name in ("trip_kind", "trip_joint", "trip_step"):
        spec.keep(name, (), "int32")
    spec.keep("steps", (), "int32")
    spec.summary = {"law": spec.summary, "safety": {k: v for k, v in monitor.parameters().items() if k != "inner"}}


_BUILDERS = {JointPid: _describe_pid, FractionalPid: _describe_fopid, JointSmc: _describe_smc, Ladrc: _describe_adrc}
