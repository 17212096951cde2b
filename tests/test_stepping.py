"""Outside code drives the loop in pieces: ``Loop.advance`` in steps of any size gives the run of
``Loop.run`` bit for bit, and the outside's torques or references (sim/external.py) reach the
joints as a closed-form check says they must."""

import numpy as np

from legsim.app.scenarios import load_config
from legsim.sim.external import external_references, external_torques
from legsim.sim.loop import Loop, run
from legsim.sim.rig import assemble


def test_advancing_in_pieces_is_the_whole_run():
    """0.4 s of the default trot stepped to 0.0037 s, 0.05 s, ... equals the one-call run."""
    _, cfg = load_config("default", [], 0, 0.4)
    whole = run(cfg, np.random.default_rng(0)).columns
    loop = Loop(assemble(cfg), np.random.default_rng(0))
    ends, t = [], 0.0
    for piece in (0.0037, 0.05, 0.001, 0.1, 0.2, 0.5):
        t += piece
        ends.append(loop.advance(t))
    assert ends[:-1] == [None] * 5 and ends[-1] == ("ok", None)
    pieces = loop.outcome("ok", None, 1.0).columns
    assert all(np.array_equal(whole[k], pieces[k], equal_nan=True) for k in whole)


def test_external_torques_reach_the_motors():
    """A constant outside command of 2 N·m on FL_hip and one far beyond the limit on FL_knee: the
    logged torque command is the outside's, clipped to the torque limit, from the first tick on."""
    _, cfg = load_config("ideal", ['control.feedforward="none"'], 0, 0.05)
    rig = assemble(cfg)
    torques = external_torques(rig)
    loop = Loop(rig, np.random.default_rng(0))
    torques.command[:] = 0.0
    torques.command[1] = 2.0
    torques.command[2] = 1e6  # beyond the limit: clipped
    assert loop.advance(0.01) is None
    c = loop.outcome("ok", None, 1.0).columns
    np.testing.assert_array_equal(c["FL_hip_tau_cmd_Nm"][1:], 2.0)
    np.testing.assert_array_equal(c["FL_knee_tau_cmd_Nm"][1:], rig.joint_model.torque_limit[2])
    np.testing.assert_array_equal(c["FR_hip_tau_cmd_Nm"][1:], 0.0)


def test_external_references_are_tracked():
    """References held by the outside: the logged q_ref is the outside's, and the scenario's PID
    (no integral action) takes the loaded FL_knee most of the 0.1 rad towards it: a P-D loop under
    load keeps an offset Δτ_load / kp (28 mrad here, kp 60 N·m/rad)."""
    _, cfg = load_config("ideal", [], 0, 0.4)
    rig = assemble(cfg)
    references = external_references(rig)
    knee0 = references.q_ref[2]
    references.q_ref[2] = knee0 + 0.1
    loop = Loop(rig, np.random.default_rng(0))
    assert loop.advance(0.4) == ("ok", None)
    c = loop.outcome("ok", None, 1.0).columns
    assert np.all(c["FL_knee_qref_rad"][1:] == knee0 + 0.1)
    moved = c["FL_knee_q_rad"][-1] - c["FL_knee_q_rad"][0]
    assert 0.6 * 0.1 < moved < 0.1
