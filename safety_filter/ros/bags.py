"""rosbag2 access with ``rosbags`` (sqlite3 and mcap; no ROS installation needed).

The people_msgs types are registered from the vendored ``.msg`` text (:data:`PEOPLE_MSGS`).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

from ..exceptions import MissingDependencyError

#: The vendored people_msgs definitions, name -> .msg text (wg-perception/people, branch ros2,
#: people_msgs 1.3.0: People and Person; the position-measurement messages are not used).
PEOPLE_MSGS: dict[str, str] = {
    name: resources.files(__package__).joinpath("msg").joinpath(f"{name}.msg").read_text("utf-8")
    for name in ("Person", "People")
}


def rosbags():
    """The ``rosbags`` modules needed here (MissingDependencyError naming the extra if absent)."""
    try:
        from rosbags import rosbag2, typesys
    except ImportError as err:
        raise MissingDependencyError("rosbags", "ros", "reading and writing bags") from err
    return rosbag2, typesys


def typestore() -> Any:
    """A rosbags typestore of ROS 2 Humble's messages plus people_msgs."""
    _, typesys = rosbags()
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    types: dict = {}
    for name, text in PEOPLE_MSGS.items():
        types.update(typesys.get_types_from_msg(text, f"people_msgs/msg/{name}"))
    store.register(types)
    return store


def storage_of(path: Path) -> str:
    """ "mcap" or "sqlite3": the storage of the rosbag2 folder ``path``."""
    return "mcap" if any(path.glob("*.mcap")) else "sqlite3"


def writer(path: Path, storage: str):
    """A rosbags Writer for a new bag at ``path`` in ``storage`` ("mcap" or "sqlite3")."""
    rosbag2, _ = rosbags()
    plugin = rosbag2.StoragePlugin.MCAP if storage == "mcap" else rosbag2.StoragePlugin.SQLITE3
    return rosbag2.Writer(path, version=8, storage_plugin=plugin)


__all__ = ["PEOPLE_MSGS", "rosbags", "storage_of", "typestore", "writer"]
