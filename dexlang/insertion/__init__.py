r"""Whitney's quasi-static peg-in-hole insertion simulator (the report's force simulator, sec. 7).

D. E. Whitney, "Quasi-static assembly of compliantly supported rigid parts", ASME J. Dyn. Sys.
Meas. Control 104(1), 1982 (the report's ref. [26]); facts in ``shared/notes/whitney-insertion.md``.
A rigid cylindrical peg held by a compliant support is pushed into a chamfered hole; Coulomb
friction ``mu`` at every contact; quasi-static (no inertia).  At each commanded depth the
simulator solves the peg's equilibrium (support spring wrench + contact forces = 0) in the
current contact mode and reports the wrench of the hole on the peg, the phase, the tilt and the
support's deflection; it stops at a jam or a wedge with an :class:`InsertionEvent`.

Conventions (the integrator relies on them)
-------------------------------------------
* 2-D, in the hole's x-z plane.  **Hole frame**: origin at the centre of the *mouth*, the circle
  where the chamfer ends and the cylindrical bore begins; ``z`` along the hole axis pointing
  out of the hole (up); ``x`` lateral.  Bore wall ``|x| = D/2`` for ``-H <= z <= 0``; chamfer
  from ``(D/2, 0)`` to ``(D/2 + w, w cot(alpha))``.
* Peg axis = the peg's (object's) own z axis; the **tip** is the centre of its lower end face;
  insertion moves it along ``-z``.  Tilt ``theta`` = rotation of the peg about ``+y``
  (right-hand rule; ``theta > 0`` leans the top towards ``+x``).
* Outputs: ``fx, fz`` [N] and ``my`` [N m] = the wrench the hole exerts **on the peg**, in the
  hole frame, moment about the **peg tip**.  :func:`wrench_about` ``(result, h)`` gives
  ``(N, 6)`` ``[fx, fy, fz, mx, my, mz]`` with the moment about the point ``h`` above the tip on
  the peg axis, ``M_P = M_tip - h (cos(theta) F_x - sin(theta) F_z)``.  For the report's 120 mm
  peg (object frame at its centre) ``h = 0.06`` maps directly onto its force area.
* ``depths`` = commanded support displacement ``s`` along ``-z`` [m] from the reference pose in
  which the undeflected peg tip is at the *nominal* mouth height; ``InitialError.axial = a``
  raises the actual hole by ``a`` (contact ``a`` earlier).  ``result.depth`` is the actual tip
  depth ``l`` below the mouth (negative above it):
  ``s = l - a + L_g (cos(theta0) - cos(theta)) + F_z / K_z``.
* Support (:class:`Compliance`): diagonal stiffness at the compliance centre ``C``, ``L_g``
  above the tip on the peg axis, in hole-frame directions: ``-K_x u`` (lateral deflection ``u``
  of ``C``), ``-K_theta phi`` (``phi = theta - theta0``); axial motion commanded by default
  (``k_axial = inf``: the push ``F_z`` is whatever the contacts need), finite ``k_axial`` lets
  the tip lag by ``F_z / K_z``.

Physics (derivations in :mod:`dexlang.insertion.statics`)
----------------------------------------------------------
Moment balance about the tip, contact forces ``N_i (n_i + mu t_i)`` (sliding, friction opposing
the insertion, on the cone edge):

.. math::
   \sum N_i g_{ix} = K_x u,\quad \sum N_i g_{iz} = F_z,\quad
   \sum N_i m_i = K_\theta\varphi + L_g\cos\theta\,K_x u - L_g\sin\theta\,F_z .

Phases: **chamfer crossing** (a bottom corner slides on the chamfer; ``F_x/F_z =
-(cos(alpha) - mu sin(alpha))/(sin(alpha) + mu cos(alpha))``; a short *pinned* transition while
the corner passes the mouth edge), **one-point contact** (peg side on the mouth edge, or the
corner on the wall, or the side flat on the wall; the tilt follows from the scalar moment
balance, solved by Newton with exact trigonometry), **two-point contact** from
``(l + r sin(theta)) tan(theta) + 2 r cos(theta) = D``, i.e. ``l theta = c D`` (geometry then
fixes ``theta ~ c D / l``, a 2x2 linear solve gives both normal forces), **jamming** (the 2x2
determinant ``Delta ~ l - 2 mu L_g theta - L_g theta^2 <= 0``: as the push grows the wrench ratio
tends to ``(0, -L_g sin(theta)/r)``, outside Whitney's parallelogram of half-height
``lambda = l/(2 r mu)`` -- a compliance centre far above the tip jams), **wedging** (two-point
contact with the line joining the contacts inside both friction cones, ``l/D < mu``, possible
only for tilts above ``c/mu``), and **insertion** to the bottom.  Everything is vectorised over
runs and depths (numpy; a 100-run x 120-depth sweep takes ~0.4 s on one core).

The report's sec. 7 sweep
-------------------------
Tolerances x in [-5, 5] mm, z in [-3, 3] mm, phi_y in [-7, 7] deg (:data:`SEC7_BOX`), moment
about the object centre (``h = 60 mm``).  Chosen parameters (:func:`sec7_geometry`,
:func:`sec7_compliance`, :func:`sec7_depths`): peg radius 10 mm, clearance ratio c = 0.02
(D = 20.408 mm, so ``c/mu = 7.6 deg`` exceeds the 7 deg tilt error: no wedging), hole 40 mm deep,
chamfer 5.5 mm wide at 25 deg from the axis (captures the 5 mm lateral error), mu = 0.15,
K_x = 100 N/m, K_theta = 0.05 N m/rad, L_g = 0 (remote centre compliance at the tip),
commanded axial motion, stroke from 4 mm above the chamfer's top to 20 mm below the nominal
mouth.  ``benchmarks/insertion/bench_sweep.py`` (100 runs, 120 depths, no jams/wedges):

=========  ======================  ===========================  ===========================
component  report (sec. 7)         this sweep (full box)        lateral error x <= 0 half
=========  ======================  ===========================  ===========================
fx         [0, 550] mN             [-506.2, 506.2] mN           [-27.3, 506.2] mN
fz         [0, 320] mN             [0, 313.6] mN                [0, 314.1] mN
my         [-33000, 0] mN mm       [-33818, 33818] mN mm        [-33818, 3915] mN mm
=========  ======================  ===========================  ===========================

The symmetric box gives a spectrum symmetric in ``fx`` and ``my`` (mirror ``x -> -x``); the
report's one-sided area (``fx >= 0`` with ``my <= 0``) is the half with the tip to the ``-x``
side of the hole: fx rises to 506 mN (8 % below 550), fz to 314 mN (2 % below 320) and my to
-33.8 N mm (2 % beyond -33.0); ``my ~ -60 mm x fx`` in both because the lateral force acts near
the tip.  The peak ``fz`` occurs in chamfer crossing, the peak ``fx`` in one-point contact at
full lateral deflection, the peak ``|my|`` in two-point contact.

Limitations
-----------
Friction is assumed to slide (opposing insertion) at every contact, as in Whitney's analysis.
Where no sliding equilibrium exists outside two-point contact -- seen only near the chamfer's
self-locking limit (``mu tan(alpha)`` above about 0.5) -- the simulator reports a jam ("no
quasi-static sliding equilibrium") instead of following a corner that sticks on the chamfer.
Wedging is reported as soon as a wedging two-point contact occurs (Whitney: it *may* wedge).
The reaction of the hole's bottom is not modelled: reaching it ends the insertion (``INSERTED``).
"""

from dexlang.insertion.geometry import (
    Compliance,
    InitialError,
    PegHoleGeometry,
    Phase,
    jamming_parallelogram,
)
from dexlang.insertion.simulator import (
    InsertionEvent,
    InsertionResult,
    simulate_batch,
    simulate_insertion,
    wrench_about,
)
from dexlang.insertion.sweep import (
    SEC7_BOX,
    SEC7_H_MOMENT,
    SEC7_REPORT_BOX,
    SweepResult,
    sec7_compliance,
    sec7_depths,
    sec7_geometry,
    sec7_sweep,
    tolerance_sweep,
)

__all__ = [
    "PegHoleGeometry",
    "Compliance",
    "InitialError",
    "Phase",
    "InsertionEvent",
    "InsertionResult",
    "simulate_insertion",
    "simulate_batch",
    "wrench_about",
    "jamming_parallelogram",
    "tolerance_sweep",
    "SweepResult",
    "SEC7_BOX",
    "SEC7_H_MOMENT",
    "SEC7_REPORT_BOX",
    "sec7_geometry",
    "sec7_compliance",
    "sec7_depths",
    "sec7_sweep",
]
