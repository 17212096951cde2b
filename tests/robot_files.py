"""Generate small quadruped URDFs for the import tests (no file is checked in)."""

from pathlib import Path

KINDS = ("hip", "thigh", "calf")  # Unitree's names for abad, hip, knee
SIGN = {"FL": (1, 1), "FR": (1, -1), "RL": (-1, 1), "RR": (-1, -1)}


def _inertial(mass: float, moments: tuple[float, float, float]) -> str:
    ixx, iyy, izz = moments
    return (f'<inertial><origin xyz="0 0 0"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>')


def quadruped_urdf(
    legs=("FL", "FR", "RL", "RR"),
    joint_name="{leg}_{kind}_joint",
    thigh_inertia=(2e-3, 2e-3, 3e-4),
    calf_mass=0.12,
    trunk_mesh: str | None = None,
    knee_type="revolute",
    knee_axis="0 1 0",
    effort=25.0,
    knee_xyz="0 0 -0.18",
    numbering=None,
    link_name="{leg}_{part}",
    knee_limits="-2.6 -0.6",
    foot_xyz="0 0 -0.18",
    foot_sphere=True,
    hip_axis="0 1 0",
    hip_drop=0.0,
    link_mesh: str | None = None,
) -> str:
    """A 7 kg quadruped with 0.18 + 0.18 m legs (A1-like layout) as URDF text. Joint names come
    from ``joint_name`` ({leg}, {kind} = hip/thigh/calf, {n} = the joint's number: 1..12 in file
    order, or ``numbering[i]`` for the i-th joint), link names from ``link_name`` ({leg}, {part}
    = hip/thigh/calf/foot, {n} = the leg's index in ``legs``); ``link_mesh``: the leg links'
    collision mesh (else a box)."""
    trunk_geom = f'<mesh filename="{trunk_mesh}"/>' if trunk_mesh else '<box size="0.3 0.2 0.1"/>'
    parts = [f'<robot name="gen"><link name="base"><collision><geometry>{trunk_geom}</geometry></collision>'
             f'{_inertial(4.0, (0.02, 0.05, 0.06))}</link>']
    count = 0
    for index, leg in enumerate(legs):
        fx, sy = SIGN[leg]
        names = []
        for kind in KINDS:
            n = count + 1 if numbering is None else numbering[count]
            count += 1
            names.append(joint_name.format(leg=leg, kind=kind, n=n))
        links = [link_name.format(leg=leg, part=part, n=index) for part in (*KINDS, "foot")]
        origins = (f"{fx * 0.15} {sy * 0.05} 0", f"0 {sy * 0.06} {-hip_drop}", knee_xyz)
        axes = ("1 0 0", hip_axis, knee_axis)
        types = ("revolute", "revolute", knee_type)
        inertials = (_inertial(0.4, (3e-4, 4e-4, 3e-4)), _inertial(0.6, thigh_inertia),
                     _inertial(calf_mass, (5e-4, 5e-4, 2e-5)) if calf_mass else "")
        parents = ["base", *links[:2]]
        for kind, name, parent, child, origin, axis, joint_type, inertial in zip(
                KINDS, names, parents, links, origins, axes, types, inertials):
            lower, upper = {"hip": "-0.8 0.8", "thigh": "-1.0 3.5", "calf": knee_limits}[kind].split()
            parts.append(f'<joint name="{name}" type="{joint_type}"><origin xyz="{origin}"/><parent link="{parent}"/>'
                         f'<child link="{child}"/><axis xyz="{axis}"/>'
                         f'<limit effort="{effort}" lower="{lower}" upper="{upper}" velocity="25"/></joint>')
            shape = f'<mesh filename="{link_mesh}"/>' if link_mesh else '<box size="0.02 0.02 0.14"/>'
            parts.append(f'<link name="{child}"><collision><origin xyz="0 0 -0.09"/><geometry>{shape}</geometry>'
                         f'</collision>{inertial}</link>')
        parts.append(f'<joint name="{links[3]}_fixed" type="fixed"><origin xyz="{foot_xyz}"/>'
                     f'<parent link="{links[2]}"/><child link="{links[3]}"/></joint>')
        sphere = '<collision><geometry><sphere radius="0.02"/></geometry></collision>' if foot_sphere else ""
        parts.append(f'<link name="{links[3]}">{sphere}{_inertial(0.03, (1e-5, 1e-5, 1e-5))}</link>')
    parts.append("</robot>")
    return "\n".join(parts)


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def box_obj(size: tuple[float, float, float]) -> str:
    """A box of ``size`` (3,) [m] centred on the origin as Wavefront OBJ text."""
    half = [v / 2 for v in size]
    vertices = [f"v {x} {y} {z}" for x in (-half[0], half[0]) for y in (-half[1], half[1]) for z in (-half[2], half[2])]
    faces = ["f 1 2 4 3", "f 5 7 8 6", "f 1 5 6 2", "f 3 4 8 7", "f 1 3 7 5", "f 2 6 8 4"]
    return "\n".join(vertices + faces)

