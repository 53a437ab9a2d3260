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
