"""The kinematic core: Pinocchio hand models, contact surfaces, rolling fingertips.

Report sec. 3.1-3.4 and 7: hands as Pinocchio models (:class:`HandModel`), analytic object and
fingertip surfaces (:func:`object_surface`, :func:`fingertip_surface`), the initial grasp
configuration (:func:`initial_state`) and the RK4 integration of joint angles and contact
parameters along an object path (:class:`RollingIntegrator`, :class:`KinematicRun`).
"""

from dexlang.kinematics.contact_frames import contact_angles, contact_rotation_ot, normal_frames
from dexlang.kinematics.grasp_geometry import GraspGeometry
from dexlang.kinematics.hand_model import HandModel
from dexlang.kinematics.initial import initial_state, tip_parameters
from dexlang.kinematics.rolling import DEFAULT_SINGULAR_THRESHOLD, ObjectPath, RollingIntegrator
from dexlang.kinematics.run import JointLimitMargin, KinematicRun
from dexlang.kinematics.state import KinematicState
from dexlang.kinematics.surfaces import (
    CylinderSide,
    EllipsoidSurface,
    HemisphereTip,
    PlanarPatch,
    SphereSurface,
    Surface,
    SurfacePoint,
    fingertip_surface,
    object_surface,
    surface_names,
)

__all__ = [
    "HandModel",
    "Surface",
    "SurfacePoint",
    "HemisphereTip",
    "SphereSurface",
    "CylinderSide",
    "PlanarPatch",
    "EllipsoidSurface",
    "object_surface",
    "fingertip_surface",
    "surface_names",
    "KinematicState",
    "initial_state",
    "tip_parameters",
    "GraspGeometry",
    "RollingIntegrator",
    "ObjectPath",
    "DEFAULT_SINGULAR_THRESHOLD",
    "KinematicRun",
    "JointLimitMargin",
    "normal_frames",
    "contact_angles",
    "contact_rotation_ot",
]
