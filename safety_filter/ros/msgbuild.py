"""Build the vendored people_msgs (``msg/``: People, Person, a CMakeLists and package.xml) for
rclpy, where no package of it exists (the pip ROS wheels have none).

With an apt-installed ROS 2, ``apt install ros-$ROS_DISTRO-people-msgs`` or ``colcon build`` of
that folder do the same. Here: cmake, a C/C++ compiler and the rosidl generators (the pip
wheels ``ros-kilted-rosidl-default-generators`` and friends, or a sourced ROS) are needed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from importlib import resources
from pathlib import Path

from ..exceptions import SafetyFilterError

#: Files of the vendored package.
FILES = ("CMakeLists.txt", "package.xml", "msg/Person.msg", "msg/People.msg")


def ros_prefixes() -> list[str]:
    """Where ROS packages are: a sourced ROS's AMENT_PREFIX_PATH, then this Python's prefix
    (the pip wheels install there)."""
    sourced = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [*sourced, sys.prefix]


def site_packages(prefix: Path) -> Path:
    """The Python package folder of an install prefix."""
    return (
        prefix
        / "lib"
        / f"python{sys.version_info.major}.{sys.version_info.minor}"
        / ("site-packages")
    )


def environment(prefix: Path, base: dict | None = None) -> dict[str, str]:
    """``base`` (default os.environ) with the built package at ``prefix`` made visible."""
    env = dict(os.environ if base is None else base)

    def prepend(name: str, value: Path) -> None:
        env[name] = os.pathsep.join(p for p in (str(value), env.get(name, "")) if p)

    prepend("PYTHONPATH", site_packages(prefix))
    prepend("LD_LIBRARY_PATH", prefix / "lib")
    prepend("AMENT_PREFIX_PATH", prefix)
    if sys.prefix not in env["AMENT_PREFIX_PATH"].split(os.pathsep):
        env["AMENT_PREFIX_PATH"] += os.pathsep + sys.prefix
    return env


def build_people_msgs(prefix: Path, *, timeout: float = 600.0) -> Path:
    """Configure, build and install people_msgs into ``prefix``; returns ``prefix``.

    Raises SafetyFilterError (the failing step and the log's last lines) on failure.
    """
    cmake = shutil.which("cmake")
    if cmake is None:
        raise SafetyFilterError("building people_msgs needs cmake (apt install cmake)")
    prefix = Path(prefix).resolve()
    env = dict(os.environ)
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(ros_prefixes())
    with tempfile.TemporaryDirectory(prefix="people_msgs-") as tmp:
        source = Path(tmp) / "people_msgs"
        package = resources.files(__package__).joinpath("msg")
        for name in FILES:
            target = source / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(package.joinpath(Path(name).name).read_text("utf-8"))
        build = Path(tmp) / "build"
        steps = (
            (
                "configure",
                [
                    cmake,
                    "-S",
                    str(source),
                    "-B",
                    str(build),
                    f"-DCMAKE_PREFIX_PATH={';'.join(ros_prefixes())}",
                    f"-DCMAKE_INSTALL_PREFIX={prefix}",
                    f"-DPython3_EXECUTABLE={sys.executable}",
                    f"-DPython3_INCLUDE_DIR={sysconfig.get_paths()['include']}",
                    "-DBUILD_TESTING=OFF",
                ],
            ),
            ("build", [cmake, "--build", str(build), "-j2"]),
            ("install", [cmake, "--install", str(build)]),
        )
        for step, command in steps:
            done = subprocess.run(
                command, env=env, capture_output=True, text=True, timeout=timeout, check=False
            )
            if done.returncode:
                tail = " | ".join((done.stdout + done.stderr).strip().splitlines()[-6:])
                raise SafetyFilterError(f"building people_msgs failed at {step}: {tail}")
    return prefix


__all__ = ["FILES", "build_people_msgs", "environment", "ros_prefixes", "site_packages"]
