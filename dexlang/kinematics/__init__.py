"""The kinematic core: Pinocchio hand models, contact surfaces, rolling fingertips.

Report sec. 3.1-3.4 and 7.  Pipeline::

    hand = HandModel.from_def(program.hand)                 # one pinocchio.Model, universe = C_h
    s0 = initial_state(hand, obj, (position, rotation), grasp)
    run = RollingIntegrator(hand, obj, grasp).run(s0, path, times, step_offset, move)
    run.to_steps_json()                                     # dexlang.plan/1 step entries

Decisions (beyond :mod:`dexlang.compiled.ir`):

* Frames: everything in ``C_h``; ``C_f`` = the IR's fingertip frame, the hemisphere centred
  at its origin with its dome toward ``+x``.  Pinocchio joints of IR hands are named
  ``<finger>_<joint>``; :attr:`HandModel.joint_names` keeps the IR names.
* ``eta = (e1, e2)``: tip normal ``(cos e1 cos e2, sin e1 cos e2, sin e2)`` in ``C_f``
  (apex at 0, hemisphere ``|e1|, |e2| <= 90 deg``); ``xi`` as written in the program (sphere /
  ellipsoid: longitude, latitude; cylinder side: angle, height; caps and box faces: the two
  other object coordinates in axis order) - see :mod:`~dexlang.kinematics.surfaces`.
* Contact frames ``A_o_i,o`` / ``A_t_i,f`` = ``R(d, delta)`` of sec. 3.3; ``gamma`` signed
  (``atan2``), so ``A_o,t`` of sec. 3.4 equals the frames' relative rotation.
* Rolling system: the report's 9 x (jno + 4) ``M'``, ``R'`` with hand-frame cross products,
  made dimensionless (velocity rows / finger reach, length parameters / their scale), solved
  per group of equal ``jno`` with the left generalised inverse (normal equations), or the
  rank-7 minimum-norm solution for redundant fingers.  RK4, four evaluations per step.
* Drift correction: Gauss-Newton projection onto the contact conditions (rank 5, object
  fixed) whenever the residual exceeds 1e-10 (m, and for ``|n_t + n_o|``); more than 1e-6 m
  left after five iterations is a loss of reach.
* Errors (:class:`~dexlang.errors.PhysicsError` with ``step``, ``time``, ``move``,
  ``finger``, ``value``): ``joint limit`` (also ``joint``, ``limit``), ``singular finger``
  (``sigma_min`` of the dimensionless ``M'_i`` below ``singular_threshold`` = 1e-3; also
  ``threshold``), ``loss of reach`` (contact off the tip hemisphere or the object patch, or
  the fingertip cannot follow), ``fingertips collide`` (two fingertips rolled into each other:
  ``fingers``, ``overlap``; :mod:`~dexlang.kinematics.fingertips`), ``numerical failure``;
  ``contact out of reach`` (``finger``,
  ``distance``) from :func:`initial_state`.  A failing run's error has ``partial_run``.
"""

from dexlang.kinematics.contact_frames import contact_angles, contact_rotation_ot, normal_frames
from dexlang.kinematics.grasp_geometry import GraspGeometry
from dexlang.kinematics.hand_model import HandModel
from dexlang.kinematics.initial import initial_state, tip_parameters
from dexlang.kinematics.rolling import DEFAULT_SINGULAR_THRESHOLD, ObjectPath, RollingIntegrator
from dexlang.kinematics.run import JointLimitMargin, KinematicRun
from dexlang.kinematics.state import KinematicState, StateStack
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
    "StateStack",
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
