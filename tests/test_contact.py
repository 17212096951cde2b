"""Acceptance 3 and 4 (issue 2): stiction, sliding and rebound of the contact layer.

Bodies on a free joint touch the terrain only through the contact layer (contact points are
sites handed to :class:`Plant`; the bodies have no collision geoms, so MuJoCo's own contacts never
act). Default material: k = 1.2e5 N/m, c = 1200 N·s/m, μs = 1.2, μd = 0.8; default 1 ms step.

Block on a plane inclined by θ (ground rises along +x; down-slope is −t, t = (cos θ, 0, sin θ)):

- holds at rest while tan θ ≤ μs (40°: tan θ = 0.839 < 1.2): it creeps < 1 mm in 2 s;
- sliding, Coulomb friction μd·N opposes the motion, N = m g cos θ, so along the slope

      sliding down:  a_down = g (sin θ − μd cos θ)   (40°: 0.294 m/s², speeding up; 55°: 3.53 m/s²)
      sliding up:    a_decel = g (sin θ + μd cos θ)  (40°: 12.3 m/s², until it stops and sticks)

- starts sliding from rest when tan θ > μs (55°: tan θ = 1.43 > 1.2).

Drop (acceptance 4): see :func:`restitution_closed_form`.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from legsim.core.config.contact import ContactConfig
from legsim.physics.model.build import add_inertial, new_spec
from legsim.physics.contact.layer import SLIP, STICK, ContactParams, contact_params
from legsim.physics.plant import Plant
from legsim.physics.terrain.surfaces import PlaneTerrain
from legsim.robots.inertia import box_inertia
from legsim.robots.quadruped import LinkMass

G = 9.81  # [m/s²], as in new_spec
DT = 1e-3  # [s], the default physics step
MATERIAL = ContactConfig()  # k = 1.2e5 N/m, c = 1200 N·s/m, μs = 1.2, μd = 0.8
BLOCK_MASS = 2.0  # [kg]
BLOCK_SIZE = np.array([0.2, 0.2, 0.02])  # [m]: flat, so the friction moment barely shifts the load
CORNERS = [(1, 1), (1, -1), (-1, 1), (-1, -1)]


def _params() -> ContactParams:
    return contact_params(MATERIAL)


def block_on_slope(slope_deg: float, v_down: float = 0.0) -> tuple[Plant, np.ndarray]:
    """A block with contact points at its four bottom corners, aligned with the slope, resting at
    the static penetration m g cos θ / (4k), moving down-slope at v_down [m/s] (negative: up-slope).
    Returns the plant and the up-slope unit vector t."""
    theta = np.deg2rad(slope_deg)
    terrain = PlaneTerrain(theta)
    spec = new_spec(DT, terrain)
    body = spec.worldbody.add_body(name="block")
    body.add_freejoint(name="root")
    add_inertial(body, LinkMass(BLOCK_MASS, np.zeros(3), box_inertia(BLOCK_MASS, BLOCK_SIZE)))
    hx, hy, hz = BLOCK_SIZE / 2
    names = []
    for i, (sx, sy) in enumerate(CORNERS):
        names.append(f"corner{i}")
        body.add_site(name=names[-1], pos=[sx * hx, sy * hy, -hz])
    plant = Plant(spec.compile(), terrain, names, np.zeros(len(names)), contact=_params())
    settle = BLOCK_MASS * G * np.cos(theta) / (len(names) * MATERIAL.stiffness)
    up_slope = np.array([np.cos(theta), 0.0, np.sin(theta)])
    qpos = np.concatenate([(hz - settle) * terrain.normal_w, terrain.geom_quat()])
    qvel = np.zeros(6)
    qvel[:3] = -v_down * up_slope
    plant.set_state(qpos, qvel)
    return plant, up_slope


def _slide(plant: Plant, up_slope: np.ndarray, duration_s: float):
    """Step for duration_s; returns time (k,), down-slope displacement (k,) [m], down-slope speed
    (k,) [m/s] and the contact modes (k, 4)."""
    x0 = plant.data.qpos[:3] @ up_slope
    n = round(duration_s / DT)
    t, s, v, mode = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((n, 4), dtype=int)
    for k in range(n):
        plant.step()
        t[k] = plant.time
        s[k] = x0 - plant.data.qpos[:3] @ up_slope
        v[k] = -plant.data.qvel[:3] @ up_slope
        mode[k] = plant.contact.mode
    return t, s, v, mode


def _fit_acceleration(t, v, t_from, t_to) -> float:
    """Slope [m/s²] of a least-squares line through v(t) on [t_from, t_to]."""
    sel = (t >= t_from) & (t <= t_to)
    return float(np.polyfit(t[sel], v[sel], 1)[0])


def test_block_holds_on_40_degrees():
    """40°, at rest, μs = 1.2: the block creeps less than 1 mm in 2 s (measured ≈ 0.03 mm: the
    stiction springs' deflection m g sin θ / (4 k_t)). Without stiction it would slide
    ½·0.294·2² = 0.59 m."""
    plant, up = block_on_slope(40.0)
    _, s, v, mode = _slide(plant, up, 2.0)
    assert abs(s[-1]) < 1e-3
    assert np.abs(s).max() < 1e-3
    assert np.all(mode[-1] == STICK)
    assert abs(v[-1]) < 1e-4


def test_block_kicked_down_slides_at_coulomb_acceleration():
    """40°, kicked down-slope at 1 m/s: a = g (sin θ − μd cos θ) = 0.294 m/s² within 5 %
    (fit of the down-slope speed on 0.2 s ≤ t ≤ 2 s, after the transient)."""
    theta = np.deg2rad(40.0)
    plant, up = block_on_slope(40.0, v_down=1.0)
    t, _, v, mode = _slide(plant, up, 2.0)
    expected = G * (np.sin(theta) - MATERIAL.mu_dynamic * np.cos(theta))
    assert _fit_acceleration(t, v, 0.2, 2.0) == pytest.approx(expected, rel=0.05)
    assert np.all(mode[t >= 0.2] == SLIP)


def test_block_kicked_up_decelerates_then_sticks():
    """40°, kicked up-slope at 1 m/s: friction and gravity both oppose the motion,
    deceleration g (sin θ + μd cos θ) = 12.3 m/s² within 5 %, stop after v²/(2a) = 4.06 cm, then
    it sticks (tan θ < μs) and creeps less than 1 mm over the remaining time."""
    theta = np.deg2rad(40.0)
    plant, up = block_on_slope(40.0, v_down=-1.0)
    t, s, v, mode = _slide(plant, up, 1.0)
    decel = G * (np.sin(theta) + MATERIAL.mu_dynamic * np.cos(theta))
    assert _fit_acceleration(t, v, 0.01, 0.06) == pytest.approx(decel, rel=0.05)  # v: down-slope speed
    assert -s.min() == pytest.approx(1.0**2 / (2 * decel), rel=0.05)  # up-slope travel
    stopped = t >= 0.2
    assert np.all(mode[stopped] == STICK)
    assert np.ptp(s[stopped]) < 1e-3


def test_block_on_55_degrees_slides_from_rest():
    """55° > atan(μs) = 50.2°: stiction cannot hold, the block slides from rest with
    a = g (sin θ − μd cos θ) = 3.53 m/s² within 5 % (fit on 0.2 s ≤ t ≤ 1 s)."""
    theta = np.deg2rad(55.0)
    plant, up = block_on_slope(55.0)
    t, s, v, mode = _slide(plant, up, 1.0)
    expected = G * (np.sin(theta) - MATERIAL.mu_dynamic * np.cos(theta))
    assert _fit_acceleration(t, v, 0.2, 1.0) == pytest.approx(expected, rel=0.05)
    assert s[-1] > 1.0  # ≈ ½·3.53·1² = 1.77 m
    assert np.all(mode[-1] == SLIP)


# -- drop ---------------------------------------------------------------------------------------

BALL_RADIUS = 0.05  # [m]
ZETA = 0.3  # damping ratio the ball's mass is chosen for
BALL_MASS = MATERIAL.damping**2 / (4 * MATERIAL.stiffness * ZETA**2)  # ζ = c / (2√(k m)) → 33.3 kg
DROP_HEIGHT = 0.2  # [m] from rest to touch-down


def restitution_closed_form(m: float, k: float, c: float, v0: float, g: float) -> float:
    """Coefficient of restitution of a mass m hitting a linear Kelvin-Voigt ground at v0 [m/s]
    under gravity g, with a contact force that never pulls.

    Penetration δ (into the ground), F = k δ + c δ̇ while F ≥ 0:
        m δ̈ = m g − k δ − c δ̇,   δ(0) = 0,  δ̇(0) = v0.
    With x = δ − δ_s, δ_s = m g / k, ω = √(k/m), ζ = c / (2 m ω), ω_d = ω √(1 − ζ²):
        x(t) = e^(−ζωt) (A cos ω_d t + B sin ω_d t),  A = −δ_s,  B = (v0 + ζ ω A) / ω_d.
    Contact ends at the first t_e > 0 with k δ + c δ̇ = 0 — while δ > 0 still: the ground would
    have to pull to keep touching — and e = −δ̇(t_e) / v0.
    Without gravity (δ_s = 0) this is e = exp(−ζ (π − 2 asin ζ) / √(1 − ζ²)); a contact that
    may pull and ends at δ = 0 gives instead exp(−ζ π / √(1 − ζ²)).
    """
    w = np.sqrt(k / m)
    zeta = c / (2 * m * w)
    wd = w * np.sqrt(1 - zeta**2)
    ds = m * g / k
    A, B = -ds, (v0 - zeta * w * ds) / wd

    def rate(t):  # δ̇(t) = ẋ(t)
        decay = np.exp(-zeta * w * t)
        return decay * ((wd * B - zeta * w * A) * np.cos(wd * t) - (wd * A + zeta * w * B) * np.sin(wd * t))

    def force(t):
        decay = np.exp(-zeta * w * t)
        return k * (decay * (A * np.cos(wd * t) + B * np.sin(wd * t)) + ds) + c * rate(t)

    grid = np.linspace(1e-12, 2 * np.pi / wd, 20001)
    first_negative = np.flatnonzero(force(grid) < 0.0)[0]
    t_end = brentq(force, grid[first_negative - 1], grid[first_negative])
    return -rate(t_end) / v0


@pytest.fixture(scope="module")
def drop():
    """A ball (contact point at its centre, radius 5 cm) dropped from rest 0.2 m above the ground.
    Records per step: vertical speed before and after, normal force, penetration."""
    terrain = PlaneTerrain(0.0)
    spec = new_spec(DT, terrain)
    body = spec.worldbody.add_body(name="ball")
    body.add_freejoint(name="root")
    add_inertial(body, LinkMass(BALL_MASS, np.zeros(3), np.full(3, 0.4 * BALL_MASS * BALL_RADIUS**2)))
    body.add_site(name="centre")
    plant = Plant(spec.compile(), terrain, ["centre"], np.array([BALL_RADIUS]), contact=_params())
    plant.set_state(np.array([0.0, 0.0, BALL_RADIUS + DROP_HEIGHT, 1.0, 0.0, 0.0, 0.0]))
    n = round((np.sqrt(2 * DROP_HEIGHT / G) + 0.1) / DT)  # fall, ≈ 50 ms contact, part of the flight
    v = np.zeros(n + 1)
    force_n, depth = np.zeros(n), np.zeros(n)
    v[0] = plant.data.qvel[2]
    for k in range(n):
        plant.step()
        v[k + 1] = plant.data.qvel[2]
        force_n[k] = plant.contact_force_l[0, 2]
        depth[k] = plant.depth[0]
    loaded = np.flatnonzero(force_n > 0.0)
    assert loaded.size and np.all(np.diff(loaded) == 1), "one contact phase expected"
    assert force_n[-1] == 0.0 and v[-1] > 0.0, "the ball must have left the ground"
    return {"v": v, "force_n": force_n, "depth": depth, "first": loaded[0], "last": loaded[-1]}


def test_drop_rebounds_with_kelvin_voigt_restitution(drop):
    """e = v_out / v_in matches :func:`restitution_closed_form` within 10 %
    (m = 33.3 kg so ζ = 0.3; measured ≈ 0.428 vs 0.421; without gravity the formula gives 0.451;
    a contact that pulls and ends at δ = 0 would give 0.295 here, 0.372 without gravity). v_in: speed at the start of the first loaded step, v_out: speed
    after the last one."""
    v_in = -drop["v"][drop["first"]]
    v_out = drop["v"][drop["last"] + 1]
    assert v_in == pytest.approx(np.sqrt(2 * G * DROP_HEIGHT), rel=0.01)  # it did fall 0.2 m
    expected = restitution_closed_form(BALL_MASS, MATERIAL.stiffness, MATERIAL.damping, v_in, G)
    assert v_out / v_in == pytest.approx(expected, rel=0.10)


def test_drop_normal_force_never_pulls(drop):
    """F_n ≥ 0 at every step, and the ball's own motion agrees: m Δv/Δt = F_n − m g, so the
    ground never accelerates it downwards more than gravity does (a ≥ −g). The contact ends
    while the ball is still δ = c·v_out / k (≈ 8.5 mm) deep, where k δ + c δ̇ reaches zero, not at
    δ = 0."""
    force_n, v = drop["force_n"], drop["v"]
    assert np.all(force_n >= 0.0)
    accel = np.diff(v) / DT
    np.testing.assert_allclose(BALL_MASS * (accel + G), force_n, rtol=0, atol=1e-6 * force_n.max())
    assert np.all(accel >= -G * (1 + 1e-9))
    v_out = v[drop["last"] + 1]
    depth_at_release = drop["depth"][drop["last"] + 1]
    assert depth_at_release == pytest.approx(MATERIAL.damping * v_out / MATERIAL.stiffness, rel=0.10)
