"""A joint controller that runs the exported C (software in the loop).

:class:`CompiledController` takes the Python controller legsim built (a SafetyMonitor around a
law of control/codegen/describe.py's EXPORTABLE), generates its C library in the numeric format
asked for, has the host compiler build it (cached by source hash: control/codegen/toolchain.py)
and calls ``legsim_ctrl_step`` through cffi's ABI mode at every tick, in place of the Python
kernels. The inputs are written into the C structs through numpy views (float32: rounded to
nearest, as a cast does); the outputs are read back as float64.

It answers what the loop asks of a safety monitor (``events``, ``tripped``, ``ignore``): the trip
itself happens in the C; the event's text is the Python monitor's for the same step.
"""

import cffi
import numpy as np

from legsim.control.base import JointController, JointFeedback, JointReference
from legsim.control.codegen.describe import describe
from legsim.control.codegen.render import GeneratedLibrary, render
from legsim.control.codegen.toolchain import host_shared_object
from legsim.control.supervisor import SafetyMonitor, _first_violation

NUMPY_TYPES = {"float64": np.float64, "float32": np.float32, "q15": np.float64, "q31": np.float64}  # the interface
INPUTS = ("q_ref", "qd_ref", "qdd_ref", "q", "qd", "tau_ff")


class CompiledController(JointController):
    """``model`` (the Python controller) compiled from its C export in ``numeric``
    ('float64' | 'float32' | 'q15' | 'q31'). ``library`` the generated source, ``has_safety`` whether the C runs
    the safety monitor."""

    def __init__(self, model: JointController, numeric: str = "float64"):
        super().__init__(model.torque_limit, model.dt)
        self.model, self.numeric = model, numeric
        self.library: GeneratedLibrary = render(describe(model, numeric), numeric)
        spec = self.library.spec
        self.uses_mass_matrix = spec.uses_mass_matrix
        self.has_safety = spec.safety
        self._monitor = model if isinstance(model, SafetyMonitor) else None
        self.events: list[dict] = [] if self._monitor is None else self._monitor.events
        ffi = cffi.FFI()
        ffi.cdef(self.library.declarations())
        self._lib = ffi.dlopen(str(host_shared_object(self.library)))
        self._ffi = ffi
        self._state = ffi.new("legsim_state_t *")
        self._inputs = ffi.new("legsim_inputs_t *")
        self._outputs = ffi.new("legsim_outputs_t *")
        dtype = NUMPY_TYPES[numeric]
        self._views = {name: self._view(getattr(self._inputs, name), dtype) for name in INPUTS}
        if spec.uses_mass_matrix:
            self._views["mass"] = self._view(self._inputs.mass, dtype).reshape(self.n, self.n)
        self._torque = self._view(self._outputs.torque, dtype)
        self._bounds = self._view(self._state.bounds, dtype).reshape(4, self.n) if spec.safety else None
        self.tripped = False
        self.reset()

    def _view(self, member, dtype) -> np.ndarray:
        return np.frombuffer(self._ffi.buffer(member), dtype=dtype)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._monitor.joint_names

    def reset(self) -> None:
        if self._monitor is not None:
            self._monitor.reset()  # the event log and the model's latch
        self._lib.legsim_ctrl_init(self._state)
        self.tripped = False
        self.torque[:] = 0.0

    def ignore(self, joints: np.ndarray) -> None:
        """As SafetyMonitor.ignore: the joints of the (n,) bool mask leave the checks (in the C state)."""
        self._monitor.ignore(joints)
        self._bounds[:, joints] = self._monitor._bounds[:, joints]

    def step(self, ref: JointReference, fb: JointFeedback, tau_ff: np.ndarray) -> np.ndarray:
        views = self._views
        for name, values in zip(INPUTS, (ref.q, ref.qd, ref.qdd, fb.q, fb.qd, tau_ff)):
            views[name][:] = values
        if self.uses_mass_matrix:
            views["mass"][:] = fb.mass_matrix
        self._lib.legsim_ctrl_step(self._state, self._inputs, self._outputs)
        self.torque[:] = self._torque
        out = self._outputs
        self.error_sq = float(out.error_sq)
        if out.tripped and not self.tripped:
            self._log_trip(fb)
        return self.torque

    def _log_trip(self, fb: JointFeedback) -> None:
        """The SafetyMonitor's event for the trip the C reported at this step."""
        out, monitor = self._outputs, self._monitor
        self.tripped = True
        inner_tau = np.frombuffer(self._ffi.buffer(self._state.inner_torque), dtype=self._torque.dtype).astype(float)
        n_bad = _first_violation(fb.q, fb.qd, inner_tau, monitor._bounds, np.empty(self.n))[2]
        monitor.consecutive, monitor.steps = int(self._state.consecutive), int(out.trip_step)
        monitor._trip(int(out.trip_kind), int(out.trip_joint), n_bad, fb.q, fb.qd, inner_tau)

    def input_bytes(self) -> bytes:
        """The legsim_inputs_t of the last step, as the C holds it (what the PIL firmware reads)."""
        return bytes(self._ffi.buffer(self._inputs))

    def output_bytes(self) -> bytes:
        """The legsim_outputs_t of the last step."""
        return bytes(self._ffi.buffer(self._outputs))

    @property
    def struct_sizes(self) -> tuple[int, int]:
        """(sizeof legsim_inputs_t, sizeof legsim_outputs_t) on the host [bytes]."""
        return self._ffi.sizeof("legsim_inputs_t"), self._ffi.sizeof("legsim_outputs_t")

    def parameters(self) -> dict:
        return self.model.parameters() | {"implementation": "c", "numeric": self.numeric}
