"""Object motions: screw motions (report sec. 3.1), time laws and object paths.

The names are loaded on first use: the checker needs only the time laws, not the paths (whose
splines import scipy).
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = [
    "ObjectPath",
    "ScrewPath",
    "SampledPath",
    "sample_motion",
    "screw_in_object_frame",
    "screw_pose",
    "screw_rotation",
    "screw_translation",
    "progress",
    "peak_rate",
    "duration_for_speed",
    "dt_for_resolution",
    "sample_times",
]

_HOME = {
    **dict.fromkeys(
        ("ObjectPath", "ScrewPath", "SampledPath", "sample_motion", "screw_in_object_frame"), "path"
    ),
    **dict.fromkeys(("screw_pose", "screw_rotation", "screw_translation"), "screw"),
    **dict.fromkeys(
        ("progress", "peak_rate", "duration_for_speed", "dt_for_resolution", "sample_times"), "timelaw"
    ),
}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(import_module(f"dexlang.motion.{_HOME[name]}"), name)
    raise AttributeError(f"module 'dexlang.motion' has no attribute {name!r}")
