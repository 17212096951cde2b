"""The `robot_file` config table: how to read a robot given as a URDF or MJCF file
(``robot.source = "path/to/robot.urdf"``). Every table is empty by default: the importer finds
the legs from the kinematic tree and where they leave the trunk (robots/imported/leg_mapping.py), the feet
as the legs' leaf links, and meshes relative to the file."""

from pydantic import model_validator

from legsim.core.config.base import Section, check_path, field
from legsim.core.layout import JOINT_NAMES, LEGS


class RobotFileConfig(Section):
    package_paths: dict[str, str] = field(
        {}, "-", "package://NAME/... mesh paths: NAME = folder, e.g. { a1_description = \"/opt/a1\" }"
    )
    joint_map: dict[str, str] = field(
        {}, "-", "our joint name = the file's joint name, e.g. { FL_abad = \"lf_haa\" }; the rest found by position"
    )
    feet: dict[str, str] = field({}, "-", "leg = foot link name, e.g. { FL = \"lf_foot\" }; default: the leg's leaf link")

    @model_validator(mode="after")
    def _known_names(self):
        for name, folder in self.package_paths.items():
            check_path(f"robot_file.package_paths.{name}", folder)
        for key in self.joint_map:
            if key not in JOINT_NAMES:
                raise ValueError(f"robot_file.joint_map: unknown joint {key!r}; allowed: {', '.join(JOINT_NAMES)}")
        for key in self.feet:
            if key not in LEGS:
                raise ValueError(f"robot_file.feet: unknown leg {key!r}; allowed: {', '.join(LEGS)}")
        return self
