"""Cases the fuzz test found in parts that are not the front end's, kept as minimal programs.

Each was first marked ``xfail(strict=True)`` with who fixes it; once fixed, the mark was taken
away and the case stays as a regression test.
"""

from __future__ import annotations

import json

from dexlang.compiler import compile_source

NO_CHAMFER = """use hands.karlsruhe
object peg { cylinder radius 10 mm length 120 mm mass 50 g at (0, 0, -145) mm }
environment { hole hole1 at (0, 0, -220) mm axis (0, 0, 1) diameter 20.408 mm depth 40 mm stiffness 50 N/mm mu 0.15 }
grasp tripod {
  contact f1 on side(90 deg, 5 mm)  model PF mu 0.4 fmax 10 N
  contact f2 on side(210 deg, 5 mm) model PF mu 0.4 fmax 10 N
  contact f3 on side(330 deg, 5 mm) model PF mu 0.4 fmax 10 N
}
task main() { grasp tripod
  FREE_MOVE translate (0, 0, -1) mm over 0.05 s force weight
}
run main()
"""


def test_a_hole_without_a_chamfer_plans_finite_numbers() -> None:
    from dexlang.plan import plan_to_json
    from dexlang.runtime import plan_program

    plan = plan_program(compile_source(NO_CHAMFER, "no_chamfer.dex"), max_steps=5)
    json.dumps(plan_to_json(plan), allow_nan=False)  # ValueError on NaN
    assert plan.error is None


TWO_AT_ONE_POINT = """use hands.karlsruhe
object crate { box size (40, 40, 40) mm mass 100 g at (0, 0, -140) mm }
environment { table desk at (0, 0, -190) mm normal (0, 0, 1) stiffness 10 N/mm mu 0.3 }
grasp pinch {
  contact f1 on +y(0 mm, 0 mm)   model PF mu 0.5 fmax 12 N
  contact f2 on -y(12 mm, 0 mm)  model PF mu 0.5 fmax 12 N
  contact f3 on -y(12 mm, 0 mm)  model PF mu 0.5 fmax 12 N
}
task main() { grasp pinch
  GUARDED_MOVE translate (0, 0, -35) mm in hand at 10 mm/s linear step 2 ms force weight
               until object.fz > 300 mN or (finger(f1).magnitude > 10 N and joint(f1, 2).torque > 0.8 N*m)
               timeout 3.5 s
  COMPLIANT_MOVE translate (15, 0, 0) mm in hand over 3 s linear step 10 ms
                 force weight + box { fx [-150, 0] mN  fz [0, 500] mN }
                 stiffness diagonal (0.5, 0.5, 0.2) N/mm, (300, 300, 300) N*mm/rad center (0, 0, -20) mm
}
run main()
"""


def test_two_fingers_at_one_point_are_an_error_at_the_grasp() -> None:
    """Two contacts at one point (a deleted '-' in table_approach.dex): the fingertips would be
    inside each other, an error at the later contact (it was an internal error: 'the grip matrix
    rank differs between steps')."""
    from dexlang.runtime import plan_program

    plan = plan_program(compile_source(TWO_AT_ONE_POINT, "two_at_one_point.dex"))
    assert plan.status == "failed" and plan.error is not None
    assert plan.error.message == "the fingertips of 'f2' and 'f3' start inside each other with this grasp"
    assert (plan.error.span.line, plan.error.span.column) == (7, 3)
