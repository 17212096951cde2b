"""What the C export needs of a built joint controller: its resolved numbers, as plain fields.

:func:`describe` reads the controller objects legsim runs (control/pid.py, fopid.py, smc.py,
eso.py inside supervisor.py's SafetyMonitor) and returns an :class:`ExportSpec`: the law's name,
the parameter fields (every derived coefficient as the Python kernel holds it: filter sections,
GL taps, ESO matrices, γ·dt ...) and the state fields the generated code keeps. The templates
(templates/*.j2) turn a spec into C; nothing is recomputed there, so the C and the Python model
run on the same numbers.

What cannot be exported is an :class:`ExportRefused` naming what is allowed.
"""

from dataclasses import asdict, dataclass, field

import numpy as np

from legsim.control.base import JointController
from legsim.control.eso import Ladrc
from legsim.control.fopid import FractionalPid
from legsim.control.numeric_fopid import Float32Fopid, QFopid
from legsim.control.numeric_pid import Float32Pid, QPid
from legsim.control.pid import ANTI_WINDUP_BACK_CALCULATION, DERIVATIVE_ON_ERROR, JointPid
from legsim.control.smc import JointSmc
from legsim.control.supervisor import SafetyMonitor
from legsim.core.config.control import C_EXPORTABLE, NUMERIC_FORMATS
from legsim.core.errors import LegsimInputError

FLOAT_FORMATS = ("float64", "float32")
EXPORTABLE = {"pid": JointPid, "smc": JointSmc, "adrc": Ladrc, "fopid": FractionalPid}  # core/config/control.py C_EXPORTABLE
FIXED_POINT_LAWS = ("pid_q", "fopid_q")  # laws with Q15/Q31 templates: the fixed-point work's QPid, QFopid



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
    numeric: str | None = None  # the one format the model's numbers are in (float32, q15, q31), None: any float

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
    if (numeric in FLOAT_FORMATS) != (spec.law not in FIXED_POINT_LAWS) or spec.numeric not in (None, numeric):
        allowed = spec.numeric or ", ".join(FLOAT_FORMATS)
        fixed = " (Q15/Q31: the PID built with control.numeric = \"q15\" or \"q31\")"
        raise ExportRefused(f"--numeric {numeric}: the {spec.law} export of this controller supports {allowed}{fixed}")
    spec.summary = inner.parameters()
    if spec.numeric is not None:  # the reduced-format models report their format, not their gains
        spec.summary = {key: np.asarray(value).tolist() for key, value in asdict(inner.gains).items()} | spec.summary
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
    _pid_state(spec, n)
    return spec


def _pid_state(spec: ExportSpec, n: int) -> None:
    spec.keep("integral", (n,))
    spec.keep("integrating", (n,), "uint8")
    spec.keep("torque", (n,))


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
        _gl_operators(spec, ops.d_coeffs, ops.i_coeffs, n)
        return spec
    _describe_sections(spec, "d", ops.d_sos, n)
    _describe_sections(spec, "i", ops.i_sos, n)
    spec.param("i_feedthrough", ops.i_feedthrough)
    _fopid_state(spec, n)
    return spec


def _gl_operators(spec: ExportSpec, d_coeffs: np.ndarray, i_coeffs: np.ndarray, n: int) -> None:
    """The GL taps of D^μ and I^λ, their ring buffers and the FOPID law's state."""
    spec.param("d_coeffs", d_coeffs)
    spec.param("i_coeffs", i_coeffs)
    terms = len(d_coeffs)
    spec.keep("d_history", (terms, n))
    spec.keep("i_history", (terms, n))
    spec.keep("d_head", (), "int32")
    spec.keep("i_head", (), "int32")
    _fopid_state(spec, n)


def _fopid_state(spec: ExportSpec, n: int) -> None:
    for name in ("d_filtered", "windup", "integral_term"):
        spec.keep(name, (n,))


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


def _describe_float32_pid(pid) -> ExportSpec:
    """numeric_pid.Float32Pid: the PID template on its float32 numbers (the same law)."""
    law, n = pid._law, pid.n
    spec = ExportSpec("pid", n, pid.dt, numeric="float32")
    for row, name in enumerate(("kp", "ki", "kd")):
        spec.param(name, law.gains[row])
    spec.param("torque_limit", law.torque_limit)
    for name, value in zip(("dt", "integral_limit", "back_calculation_gain", "separation_rad", "reference_weight"),
                           law.scalars):
        spec.param(name, value)
    spec.param("anti_windup", law.anti_windup, "int32")
    _describe_sections(spec, "rate", np.zeros((0, 6)) if pid._sos is None else pid._sos, n)
    _pid_state(spec, n)
    return spec


def _q_spec(law_name: str, controller) -> tuple[ExportSpec, str]:
    """A Q model's spec with its signal formats, integer coefficients and theirs; and its word type."""
    law = controller._law
    spec = ExportSpec(law_name, controller.n, controller.dt, numeric=f"q{law.bits - 1}")
    spec.param("frac", law.frac, "int32")
    spec.param("coeffs", law.coeffs, "int64")
    spec.param("coeff_frac", law.coeff_frac, "int32")
    return spec, "int16" if law.bits == 16 else "int32"


def _describe_q_pid(pid) -> ExportSpec:
    """numeric_pid.QPid: its integers (gains, limits, CMSIS DF1 coefficients) and formats; the
    inputs' scales 2^f and the torque's 2^(−f) as exact doubles."""
    spec, word = _q_spec("pid_q", pid)
    law, n = pid._law, pid.n
    spec.param("has_integral", law.has_integral.astype(int), "uint8")
    spec.param("anti_windup", law.anti_windup, "int32")
    spec.param("derivative_on", law.derivative_on, "int32")
    spec.param("filter_post_shift", law.filter_post_shift, "int32")
    position, velocity, torque = law.frac[0], law.frac[1], law.frac[6]
    spec.param("input_scale", np.ldexp(1.0, np.stack([position, velocity, torque]).astype(int)))
    spec.param("output_scale", np.ldexp(1.0, -torque.astype(int)))
    sections = len(law.filter_coeffs)
    if sections:
        spec.param("filter_coeffs", law.filter_coeffs, "int64")
        spec.keep("filter_state", (sections, 4, n), word)
    spec.keep("integral", (n,), word)
    spec.keep("torque_q", (n,), word)
    spec.keep("integrating", (n,), "uint8")
    return spec


def _describe_float32_fopid(fopid) -> ExportSpec:
    """numeric_fopid.Float32Fopid: the GL FOPID template on its float32 numbers (the same law)."""
    law, n = fopid._law, fopid.n
    spec = ExportSpec("fopid_gl", n, fopid.dt, numeric="float32")
    for name in ("kp", "ki", "kd", "torque_limit"):
        spec.param(name, getattr(law, name))
    pole, _, integral_limit, k_b, weight = law.scalars
    for name, value in (("filter_pole", pole), ("integral_limit", integral_limit), ("back_calculation_gain", k_b),
                        ("reference_weight", weight)):
        spec.param(name, value)
    spec.param("back_calculation", int(law.back_calculation), "int32")
    _gl_operators(spec, law.d_coeffs, law.i_coeffs, n)
    return spec


def _describe_q_fopid(fopid) -> ExportSpec:
    """numeric_fopid.QFopid: its integers (gains with dt^∓α, limits, GL weights) and formats."""
    spec, word = _q_spec("fopid_q", fopid)
    law, n = fopid._law, fopid.n
    spec.param("d_weights", law.d_weights, "int64")
    spec.param("d_frac", law.d_frac, "int32")
    spec.param("i_weights", law.i_weights, "int64")
    spec.param("i_frac", law.i_frac, "int32")
    spec.param("back_calculation", int(law.back_calculation), "int32")
    spec.param("on_error", int(law.on_error), "int32")
    position, torque = law.frac[0], law.frac[8]
    spec.param("input_scale", np.ldexp(1.0, np.stack([position, torque]).astype(int)))
    spec.param("output_scale", np.ldexp(1.0, -torque.astype(int)))
    terms = len(law.d_weights)
    spec.keep("d_history", (terms, n), word)
    spec.keep("i_history", (terms, n), word)
    spec.keep("d_head", (), "int32")
    spec.keep("i_head", (), "int32")
    for name in ("filtered", "windup_q", "term"):
        spec.keep(name, (n,), word)
    return spec


_BUILDERS = {JointPid: _describe_pid, FractionalPid: _describe_fopid, JointSmc: _describe_smc, Ladrc: _describe_adrc,
             Float32Pid: _describe_float32_pid, QPid: _describe_q_pid, Float32Fopid: _describe_float32_fopid,
             QFopid: _describe_q_fopid}
