"""Object motions: screw motions (report sec. 3.1), time laws and object paths."""

from dexlang.motion.path import ObjectPath, SampledPath, ScrewPath, sample_motion, screw_in_object_frame
from dexlang.motion.screw import screw_pose, screw_rotation, screw_translation
from dexlang.motion.timelaw import dt_for_resolution, duration_for_speed, peak_rate, progress, sample_times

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
