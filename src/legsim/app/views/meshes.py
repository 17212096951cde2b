"""Triangle meshes of MuJoCo's primitive geoms in the geom's own frame, for the replay (which moves
them by the logged geom poses): box, sphere, capsule and cylinder (axis along local z, as MuJoCo)."""

import numpy as np

RING = 12  # vertices around a sphere / capsule / cylinder
BOX_FACES = np.array(
    [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
     [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
)  # fmt: skip


def geom_mesh(kind: str, size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (v, 3) [m], triangles (f, 3) vertex indices) of a MuJoCo geom of ``kind`` and
    ``size`` (box half-extents; sphere radius; capsule/cylinder radius and half-length)."""
    if kind == "box":
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        return corners * size[:3], BOX_FACES
    if kind == "sphere":
        return _lathe(size[0], 0.0, RING // 2)
    if kind == "capsule":
        return _lathe(size[0], size[1], RING // 2)
    if kind == "cylinder":
        return _lathe(size[0], size[1], 0)
    raise ValueError(f"no mesh for geom kind {kind!r}")


def _lathe(radius: float, half_length: float, cap_rings: int) -> tuple[np.ndarray, np.ndarray]:
    """A surface of revolution about z: a cylinder of ``half_length`` with hemispherical caps of
    ``cap_rings`` rings (0: flat caps). Returns (vertices, triangles)."""
    if cap_rings:
        polar = np.linspace(0.0, np.pi / 2, cap_rings + 1)[1:]  # from the pole towards the equator
        top = [(radius * np.sin(a), half_length + radius * np.cos(a)) for a in polar]
        profile = top + [(r, -z) for r, z in reversed(top)]
        poles = (half_length + radius, -half_length - radius)
    else:
        profile = [(radius, half_length), (radius, -half_length)]
        poles = (half_length, -half_length)
    angles = np.linspace(0.0, 2 * np.pi, RING, endpoint=False)
    rings = [np.column_stack([r * np.cos(angles), r * np.sin(angles), np.full(RING, z)]) for r, z in profile]
    vertices = np.vstack([[0.0, 0.0, poles[0]], *rings, [0.0, 0.0, poles[1]]])
    faces = []
    nxt = np.roll(np.arange(RING), -1)
    first, last, bottom = 1, 1 + RING * (len(rings) - 1), len(vertices) - 1
    faces += [[0, first + i, first + nxt[i]] for i in range(RING)]
    for k in range(len(rings) - 1):
        a, b = 1 + RING * k, 1 + RING * (k + 1)
        for i in range(RING):
            faces += [[a + i, b + i, b + nxt[i]], [a + i, b + nxt[i], a + nxt[i]]]
    faces += [[bottom, last + nxt[i], last + i] for i in range(RING)]
    return vertices, np.array(faces)
