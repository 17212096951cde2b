"""Terrains and materials (issue 4): geometry against closed forms, the contact layer on them, and
MuJoCo's geoms against our heights.

Plane inclined by θ rising along azimuth φ:   h(x, y) = tan θ (x cos φ + y sin φ),
                                              n = (−sin θ cos φ, −sin θ sin φ, cos θ).
Stairs (rise a, run b, first riser at x0):    h(x) = a·min(⌊(x − x0)/b⌋ + 1, count) for x ≥ x0.
Height field: bilinear between samples, so it reproduces its samples and any plane exactly.
Soft ground ramp (δt):  F_s(δ) = k·s(δ/δt)·δ, s(u) = 3u² − 2u³, F_s = kδ beyond δt.
"""

import mujoco
import numpy as np
import pytest

from legsim.core.config.terrain import (
    MATERIALS,
    RoughConfig,
    TerrainConfig,
    load_material,
)
from legsim.physics.model.build import add_inertial, new_spec
from legsim.physics.contact.layer import STICK, ContactParams, _normal_law
from legsim.physics.plant import Plant
from legsim.physics.terrain.surfaces import (
    GridTerrain,
    PlaneTerrain,
    StairsTerrain,
    make_terrain,
)
from legsim.robots.inertia import box_inertia
from legsim.robots.quadruped import LinkMass

G = 9.81  # [m/s²], as in new_spec
DT = 1e-3  # [s]
RNG = np.random.default_rng(7)


def _material(name: str) -> ContactParams:
    return ContactParams(**{key: float(value) for key, value in load_material(name).items()}, stick_speed=1e-3)


# -- geometry -----------------------------------------------------------------------------------
def test_plane_with_azimuth_matches_closed_form():
    theta, phi = np.deg2rad(10.0), np.deg2rad(37.0)
    terrain = PlaneTerrain(theta, phi)
    xy = RNG.uniform(-3, 3, size=(50, 2))
    expected_h = np.tan(theta) * (xy[:, 0] * np.cos(phi) + xy[:, 1] * np.sin(phi))
    n = np.array([-np.sin(theta) * np.cos(phi), -np.sin(theta) * np.sin(phi), np.cos(theta)])
    np.testing.assert_allclose(terrain.height(xy), expected_h, atol=1e-12)
    np.testing.assert_allclose(terrain.normal(xy), np.broadcast_to(n, (50, 3)), atol=1e-12)
    # a point 5 cm above the plane along n is 5 cm away (exact for a plane)
    on_ground = np.column_stack([xy, expected_h])
    np.testing.assert_allclose(terrain.signed_distance(on_ground + 0.05 * n), 0.05, atol=1e-12)
    # the kernel path (what the contact layer uses) agrees with the plane's fast path
    from legsim.physics.terrain.ground_query import ground_distance

    d, *normal = ground_distance(terrain.ground, *(on_ground[0] + 0.05 * n))
    assert d == pytest.approx(0.05, abs=1e-12) and np.allclose(normal, n)
    # the MuJoCo plane geom's +z is the normal
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, terrain.geom_quat())
    np.testing.assert_allclose(rotation.reshape(3, 3)[:, 2], n, atol=1e-12)


def test_stairs_heights_and_edges():
    """5 steps of 5 cm, 30 cm run, first riser at 0.8 m: h just before/after each riser; a point
    above a nosing measures its distance to the edge, along the radial normal."""
    t = StairsTerrain(0.05, 0.30, 5, 0.8)
    risers = 0.8 + 0.30 * np.arange(5)
    eps = 1e-6
    np.testing.assert_allclose(t.height(np.column_stack([risers - eps, np.zeros(5)])), 0.05 * np.arange(5))
    np.testing.assert_allclose(t.height(np.column_stack([risers + eps, np.zeros(5)])), 0.05 * np.arange(1, 6))
    assert t.height_at(50.0, 3.0) == pytest.approx(0.25)  # the landing
    assert t.height_at(-5.0, 0.0) == 0.0
    # above the nosing of step 2 (edge at x = 1.1, z = 0.10), 3 cm out and 4 cm up: distance 5 cm
    edge = np.array([1.1, 0.0, 0.10])
    point = edge + np.array([-0.03, 0.4, 0.04])
    distance, normal = t._query(point[None])
    assert distance[0] == pytest.approx(0.05, abs=1e-12)
    np.testing.assert_allclose(normal[0], [-0.6, 0.0, 0.8], atol=1e-12)
    # inside step 2, 5 mm behind its riser and 1 cm below its tread: 5 mm deep, normal −x
    distance, normal = t._query(np.array([[1.105, 0.0, 0.09]]))
    assert distance[0] == pytest.approx(-0.005, abs=1e-12)
    np.testing.assert_allclose(normal[0], [-1.0, 0.0, 0.0], atol=1e-12)
    # on a tread, away from edges: vertical distance
    assert t.signed_distance(np.array([1.25, 0.0, 0.12])) == pytest.approx(0.02, abs=1e-12)  # h = 0.10


def test_height_field_interpolates_samples_and_planes():
    x, y = np.linspace(-1, 1, 21), np.linspace(-0.5, 0.5, 11)
    heights = RNG.normal(0, 0.01, size=(y.size, x.size))
    field = GridTerrain(heights, x[0], y[0], 0.1, 0.1)
    grid_xy = np.stack(np.meshgrid(x, y), axis=-1)  # (ny, nx, 2)
    np.testing.assert_allclose(field.height(grid_xy), heights, atol=1e-12)
    # cell centre: the mean of its four corners (bilinear)
    assert field.height_at(-0.95, -0.45) == pytest.approx(heights[:2, :2].mean(), abs=1e-12)
    # a plane h = a x + b y is reproduced exactly, with its normal (−a, −b, 1)/‖·‖
    a, b = 0.2, -0.1
    plane = GridTerrain(a * grid_xy[..., 0] + b * grid_xy[..., 1], x[0], y[0], 0.1, 0.1)
    probe = RNG.uniform([-0.9, -0.4], [0.9, 0.4], size=(30, 2))
    np.testing.assert_allclose(plane.height(probe), a * probe[:, 0] + b * probe[:, 1], atol=1e-12)
    expected_n = np.array([-a, -b, 1.0]) / np.sqrt(a * a + b * b + 1)
    np.testing.assert_allclose(plane.normal(probe), np.broadcast_to(expected_n, (30, 3)), atol=1e-12)


def test_rough_ground_is_seeded_bounded_and_flat_at_the_start():
    cfg = TerrainConfig(kind="rough", rough=RoughConfig(amplitude=0.02, seed=3))
    a, b = make_terrain(cfg), make_terrain(cfg)
    other = make_terrain(TerrainConfig(kind="rough", rough=RoughConfig(amplitude=0.02, seed=4)))
    np.testing.assert_array_equal(a.heights, b.heights)
    assert not np.allclose(a.heights, other.heights)
    assert np.abs(a.heights).max() <= 0.02 + 1e-12
    assert np.abs(a.heights).max() > 0.015  # the blend keeps most of the peak amplitude
    x, _ = a.sample_points()
    assert np.all(a.heights[:, x <= cfg.rough.start_x] == 0.0)


# -- contact layer on the terrains ---------------------------------------------------------------
BLOCK_MASS = 2.0  # [kg]
BLOCK_SIZE = np.array([0.2, 0.2, 0.02])  # [m]
CORNERS = [(1, 1), (1, -1), (-1, 1), (-1, -1)]


def _block_on(terrain: PlaneTerrain, material: ContactParams, mass: float = BLOCK_MASS) -> Plant:
    """A block of ``mass`` [kg] with contact points at its four bottom corners, aligned with the
    plane and resting at the static penetration m g cos θ / (4k)."""
    spec = new_spec(DT, terrain)
    body = spec.worldbody.add_body(name="block")
    body.add_freejoint(name="root")
    add_inertial(body, LinkMass(mass, np.zeros(3), box_inertia(mass, BLOCK_SIZE)))
    hx, hy, hz = BLOCK_SIZE / 2
    names = [f"corner{i}" for i in range(4)]
    for name, (sx, sy) in zip(names, CORNERS):
        body.add_site(name=name, pos=[sx * hx, sy * hy, -hz])
    plant = Plant(spec.compile(), terrain, names, np.zeros(4), contact=material)
    settle = mass * G * terrain.normal_w[2] / (4 * material.stiffness)
    plant.set_state(np.concatenate([(hz - settle) * terrain.normal_w, terrain.geom_quat()]))
    return plant


def test_block_on_slope_with_azimuth_carries_m_g_cos_theta():
    """20° slope rising along φ = 130° (tan 20° = 0.36 < μs): at rest after 1 s, the normal force
    (along each point's normal) sums to m g cos θ and the friction to m g sin θ, within 1 %; it
    sticks."""
    theta, phi = np.deg2rad(20.0), np.deg2rad(130.0)
    material = _material("concrete")
    plant = _block_on(PlaneTerrain(theta, phi), material)
    for _ in range(1000):
        plant.step()
    normal = plant.contact_force_l[:, 2].sum()
    friction = np.hypot(*plant.contact_force_l[:, :2].sum(axis=0))
    assert normal == pytest.approx(BLOCK_MASS * G * np.cos(theta), rel=0.01)
    assert friction == pytest.approx(BLOCK_MASS * G * np.sin(theta), rel=0.01)
    np.testing.assert_allclose(plant.foot_normal_w, np.broadcast_to(plant.terrain.normal_w, (4, 3)), atol=1e-12)
    assert np.all(plant.contact.mode == STICK)


def test_soft_ground_standing_penetration_is_m_g_over_n_k():
    """soft_ground (k = 1e4 N/m, 1 mm ramp), a 12 kg block (the robot's mass) on four points:
    mean penetration m g/(4 k) = 2.94 mm within 10 % (beyond the ramp F_s = kδ, so the ramp does
    not shift it); the normal forces carry m g within 1 %."""
    material = _material("soft_ground")
    mass = 12.0
    plant = _block_on(PlaneTerrain(0.0), material, mass)
    for _ in range(1500):
        plant.step()
    expected = mass * G / (4 * material.stiffness)
    assert plant.depth.mean() == pytest.approx(expected, rel=0.10)
    assert plant.contact_force_l[:, 2].sum() == pytest.approx(mass * G, rel=0.01)


def test_stiffness_ramp_closed_form():
    """F_s(δ) = k s(δ/δt) δ, tangent stiffness k (s + u s'), damping c s; k and c beyond δt."""
    material = _material("soft_ground")
    k, c, ramp = material.stiffness, material.damping, material.transition_depth
    depth = np.array([-1e-3, 0.0, 0.25e-3, 0.5e-3, 1e-3, 3e-3])
    u = np.clip(depth / ramp, 0, 1)
    s = u * u * (3 - 2 * u)
    spring, k_tangent, damping = _normal_law(depth, material)
    np.testing.assert_allclose(spring, k * s * np.maximum(depth, 0), atol=1e-12)
    np.testing.assert_allclose(k_tangent, k * (s + u * 6 * u * (1 - u)), atol=1e-9)
    np.testing.assert_allclose(damping, c * s, atol=1e-12)
    # inside the ramp the tangent stiffness is dF_s/dδ (central difference)
    h = 1e-8
    numeric = (_normal_law(depth[2:4] + h, material)[0] - _normal_law(depth[2:4] - h, material)[0]) / (2 * h)
    np.testing.assert_allclose(numeric, k_tangent[2:4], rtol=1e-6)


def test_material_packs():
    """Every pack loads with k, c, μs ≥ μd; concrete is the historic contact default."""
    assert {"concrete", "rubber_mat", "grass", "mud", "ice"} <= set(MATERIALS)
    for name in MATERIALS:
        pack = load_material(name)
        assert pack["stiffness"] > 0 and pack["damping"] >= 0
        assert 0 <= pack["mu_dynamic"] <= pack["mu_static"]
    from legsim.core.config.contact import ContactConfig

    defaults = ContactConfig().model_dump()
    assert all(defaults[key] == value for key, value in load_material("concrete").items() if key in defaults)


PACK_TROT_S = 3.0  # [s] the default trot (0.5 m/s after a 1 s ramp) on each pack


@pytest.fixture(scope="module")
def pack_trots():
    """Summary of the default trot, PACK_TROT_S long, on each material pack (same seed)."""
    from legsim.app.scenarios import load_config
    from legsim.sim.loop import run

    summaries = {}
    for name in MATERIALS:
        _, cfg = load_config("default", [f'terrain.material="{name}"'], None, PACK_TROT_S)
        summaries[name] = run(cfg, np.random.default_rng(cfg.sim.seed)).summary
    return summaries


def test_material_packs_walk_and_slip_in_order(pack_trots):
    """On every pack but ice the default trot walks the 3 s: no fall, no safety stop, roll and
    pitch under 15°, within 15 % of concrete's distance. The feet slide more the less grip and
    the softer the ground (summary foot_slip_m, same command and seed): ice (μd 0.05) > mud
    (0.3, k 1e4 N/m) > grass (0.45, 2e4 N/m) > concrete (0.8, 1.2e5 N/m) — ice even though its
    run may end early in a fall (test below)."""
    for name, s in pack_trots.items():
        if name == "ice":
            continue
        assert s["status"] == "ok" and s["safety_events"] == [], name
        assert s["roll_max_deg"] < 15.0 and s["pitch_max_deg"] < 15.0, name
        assert s["distance_m"] == pytest.approx(pack_trots["concrete"]["distance_m"], rel=0.15), name
    slip = {name: pack_trots[name]["foot_slip_m"] for name in ("ice", "mud", "grass", "concrete")}
    print("foot slip [m]", slip)
    assert slip["ice"] > slip["mud"] > slip["grass"] > slip["concrete"]


@pytest.mark.xfail(strict=True, reason="the default trot is not controlled on ice (μd 0.05): it falls at 1.3 s "
                   "(seed 0; seeds 1 and 3 survive 6 s rolling 33-39°), also at 0.1-0.2 m/s and trotting in place")
def test_default_trot_walks_on_ice(pack_trots):
    s = pack_trots["ice"]
    assert s["status"] == "ok" and s["roll_max_deg"] < 15.0 and s["pitch_max_deg"] < 15.0


# -- MuJoCo's geometry matches ours ---------------------------------------------------------------
def _ray_heights(terrain, xy: np.ndarray) -> np.ndarray:
    """Ground heights seen by MuJoCo: mj_ray straight down from 2 m onto the terrain's geoms."""
    model = new_spec(DT, terrain).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    geom = np.zeros(1, dtype=np.int32)
    top = 2.0
    out = np.empty(len(xy))
    for i, (x, y) in enumerate(xy):
        out[i] = top - mujoco.mj_ray(model, data, np.array([x, y, top]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geom)
    return out


def test_mujoco_plane_matches():
    terrain = PlaneTerrain(np.deg2rad(10.0), np.deg2rad(-60.0))
    xy = RNG.uniform(-2, 2, size=(20, 2))
    np.testing.assert_allclose(_ray_heights(terrain, xy), terrain.height(xy), atol=1e-9)


def test_mujoco_stair_boxes_match():
    terrain = StairsTerrain(0.05, 0.30, 5, 0.8)
    xy = np.column_stack([np.linspace(0.0, 3.0, 61) + 0.003, RNG.uniform(-1, 1, 61)])
    np.testing.assert_allclose(_ray_heights(terrain, xy), terrain.height(xy), atol=1e-9)


def test_mujoco_hfield_matches_samples():
    """At the grid samples exactly (1e-6 m: MuJoCo stores float32); between samples MuJoCo's two
    triangles per cell differ from our bilinear patch by O(curvature·dx²) (< 1 mm here)."""
    terrain = make_terrain(
        TerrainConfig(kind="rough", rough=RoughConfig(extent_x=(-0.5, 2.5), extent_y=(-0.5, 0.5), start_x=0.0))
    )
    x, y = terrain.sample_points()
    ix, iy = RNG.integers(1, x.size - 1, 40), RNG.integers(1, y.size - 1, 40)
    samples = np.column_stack([x[ix], y[iy]])
    np.testing.assert_allclose(_ray_heights(terrain, samples), terrain.heights[iy, ix], atol=1e-6)
    between = samples + RNG.uniform(0, terrain.dx, size=samples.shape)
    np.testing.assert_allclose(_ray_heights(terrain, between), terrain.height(between), atol=1e-3)
