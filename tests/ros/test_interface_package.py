"""The interface package is what colcon and rosidl expect, checked without ROS: package.xml
through catkin_pkg (the parser colcon-ros itself uses), CMakeLists.txt against the files and
the dependencies it must name."""

from __future__ import annotations

import re
from pathlib import Path

from catkin_pkg.package import parse_package

PACKAGE = Path(__file__).resolve().parents[2] / "ros" / "allocsvc_interfaces"

_TYPE_REFERENCE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)/([A-Za-z][A-Za-z0-9]*)", re.M)
"""The package of each ``pkg/Type field`` line of a .msg/.srv file."""


def _generated_interfaces() -> tuple[list[str], list[str]]:
    """The files and the DEPENDENCIES of ``rosidl_generate_interfaces`` in CMakeLists.txt."""
    text = (PACKAGE / "CMakeLists.txt").read_text()
    call = re.search(r"rosidl_generate_interfaces\(\$\{PROJECT_NAME\}(.*?)\)", text, re.S)
    assert call is not None, "CMakeLists.txt does not call rosidl_generate_interfaces"
    files_part, _, dependencies_part = call.group(1).partition("DEPENDENCIES")
    return re.findall(r'"([^"]+)"', files_part), dependencies_part.split()


def test_package_xml_is_a_valid_format_3_interface_package() -> None:
    """catkin_pkg validates it as colcon-ros reads it: an ament_cmake package in
    rosidl_interface_packages, built with rosidl_default_generators."""
    package = parse_package(str(PACKAGE / "package.xml"))
    package.validate()  # raises InvalidPackage on any format-3 violation
    assert package.package_format == 3
    assert package.name == PACKAGE.name
    assert package.get_build_type() == "ament_cmake"
    assert "rosidl_interface_packages" in [group.name for group in package.member_of_groups]
    assert {d.name for d in package.buildtool_depends} == {
        "ament_cmake",
        "rosidl_default_generators",
    }
    assert "rosidl_default_runtime" in {d.name for d in package.exec_depends}
    depends = {d.name for d in package.build_depends} & {d.name for d in package.exec_depends}
    assert depends == {"geometry_msgs", "std_msgs"}


def test_cmakelists_generates_every_definition_and_names_its_dependencies() -> None:
    """Every .msg/.srv file is generated (one left out would be missing from a colcon build);
    every package a definition refers to is a DEPENDENCY and a package.xml <depend>."""
    files, dependencies = _generated_interfaces()
    on_disk = sorted(
        str(path.relative_to(PACKAGE))
        for kind in ("msg", "srv")
        for path in PACKAGE.glob(f"{kind}/*.{kind}")
    )
    assert sorted(files) == on_disk
    assert len(files) == len(set(files))
    referenced = {
        match.group(1)
        for name in files
        for match in _TYPE_REFERENCE.finditer((PACKAGE / name).read_text())
    }
    assert referenced - {PACKAGE.name} == set(dependencies)
    package_xml = (PACKAGE / "package.xml").read_text()
    for dependency in dependencies:
        assert f"<depend>{dependency}</depend>" in package_xml
