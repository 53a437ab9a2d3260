"""The parser: every construct becomes its AST node, and each node's span covers exactly the
text of that construct (checked by cutting the span out of the source)."""

from __future__ import annotations

import pytest

from dexlang.errors import SourceErrors, SourceSpan
from dexlang.syntax import ast, parse, parse_expression, parse_statements

SOURCE = """\
use hands.karlsruhe
use "lib/peg.dex"
const r = 9 mm   // a comment
const c30 = cos(30 deg)  # another comment
hand test {
  sensors object_wrench, contact_force
  finger f1 {
    base at (0, 50, -80) mm rotation [[0, -1, 0], [0, 0, 1], [-1, 0, 0]]
    joint th1 { axis (0, 0, 1) limits [-90, 90] deg torque [-0.5, 0.5] N*m }
    link 20 mm
    turn 90 deg about (1, 0, 0)
    joint th2 { axis (0, 0, 1) limits [-90, 90] deg torque [-0.5, 0.5] N·m }
    link (55, 0, 0) mm
    tip hemisphere radius 10 mm
  }
}
hand u from urdf "x.urdf" { finger ff tip_frame "fftip" radius 8 mm }
object peg {
  cylinder radius r length 120 mm
  mass 50 g
  com (0, 0, 0) mm
  at (0, 0, -160) mm
  rotation 30 deg about (0, 0, 1)
}
environment {
  table bench at (0, 0, -300) mm normal (0, 0, 1) stiffness 10 N/mm mu 0.5
  hole h1 at (0, 0, -250) mm axis (0, 0, 1) diameter 18.4 mm depth 40 mm chamfer 1 mm at 45 deg
}
grasp g1 {
  contact f1 on side(90 deg, 40 mm) model PF mu 0.4 fmax 8 N
  contact f2 on +x(1 mm, 2 mm) model SF mu 0.4 mu_n 2 mm fmax 8 N;
}
task approach(h: mm, t) {
  FREE_MOVE translate (0, 0, -h) in hand over t quintic step 10 ms force weight
}
task main() {
  grasp g1
  approach(40 mm, 2 s)
  repeat 3 { approach(1 mm, 1 s); }
  GUARDED_MOVE translate (0, 0, -20) mm at 5 mm/s linear step 1 mm
     force weight + box { fx [0, 550] mN, fz [0, 320] mN my [-33000, 0] mN*mm }
     until object.fz > 200 mN or (finger(f1).force > 2 N and joint(f1, 2).torque < -0.3 N*m) timeout 6 s
  COMPLIANT_MOVE screw axis (0, 0, 1) through (0, 0, 0) mm angle 90 deg distance 5 mm in object over 3 s
     force weight + spectrum(h1, x [-5, 5] mm, phi_y [-7, 7] deg, runs 27) + wrench((0, 0, 1) N, (0, 0, 0) N*mm)
     stiffness lateral 0.5 N/mm angular 200 N*mm/rad center (0, 0, -60) mm into h1 error x 2 mm, phi_y 1 deg
  FREE_MOVE rotate 30 deg about (0, 0, 1) through (0, 0, 0) mm in object at 20 deg/s trapezoidal step 0.1 deg force none
}
run main()
"""


def cut(source: str, span: SourceSpan) -> str:
    """The text a span covers."""
    lines = source.splitlines()
    if span.line == span.end_line:
        return lines[span.line - 1][span.column - 1 : span.end_column - 1]
    parts = [lines[span.line - 1][span.column - 1 :]]
    parts += lines[span.line : span.end_line - 1]
    parts.append(lines[span.end_line - 1][: span.end_column - 1])
    return "\n".join(parts)


@pytest.fixture(scope="module")
def module() -> ast.Module:
    return parse(SOURCE, "t.dex")


def items(module: ast.Module, kind: type) -> list:
    return [i for i in module.items if isinstance(i, kind)]


def test_item_kinds_in_order(module: ast.Module) -> None:
    kinds = [type(i).__name__ for i in module.items]
    assert kinds == [
        "Use",
        "Use",
        "Const",
        "Const",
        "HandAst",
        "UrdfHandAst",
        "ObjectAst",
        "EnvAst",
        "GraspAst",
        "TaskAst",
        "TaskAst",
        "RunAst",
    ]


def test_uses_and_consts(module: ast.Module) -> None:
    std, path = items(module, ast.Use)
    assert (std.module, std.is_path) == ("hands.karlsruhe", False)
    assert (path.module, path.is_path) == ("lib/peg.dex", True)
    assert cut(SOURCE, std.span) == "use hands.karlsruhe"
    assert cut(SOURCE, path.span) == 'use "lib/peg.dex"'
    r, c30 = items(module, ast.Const)
    assert cut(SOURCE, r.span) == "const r = 9 mm"
    assert cut(SOURCE, r.name.span) == "r"
    assert r.value == ast.Number(9.0, "mm", r.value.span, True)
    assert isinstance(c30.value, ast.Call) and c30.value.func.name == "cos"
    assert cut(SOURCE, c30.value.span) == "cos(30 deg)"


def test_hand(module: ast.Module) -> None:
    (hand,) = items(module, ast.HandAst)
    assert [s.name for s in hand.sensors] == ["object_wrench", "contact_force"]
    (finger,) = hand.fingers
    assert cut(SOURCE, finger.name.span) == "f1"
    kinds = [type(i).__name__ for i in finger.items]
    assert kinds == ["Base", "JointAst", "Link", "Turn", "JointAst", "Link", "Tip"]
    base, j1, link, turn, j2, link2, tip = finger.items
    assert cut(SOURCE, base.span).startswith("base at (0, 50, -80) mm rotation [[")
    assert cut(SOURCE, base.rotation.value.span) == "[[0, -1, 0], [0, 0, 1], [-1, 0, 0]]"
    assert cut(SOURCE, j1.span) == "joint th1 { axis (0, 0, 1) limits [-90, 90] deg torque [-0.5, 0.5] N*m }"
    assert [p.key.name for p in j1.props] == ["axis", "limits", "torque"]
    assert j1.props[2].value.unit == "N*m"
    assert j2.props[2].value.unit == "N*m"  # N·m is the same unit
    assert cut(SOURCE, link.span) == "link 20 mm"
    assert cut(SOURCE, turn.span) == "turn 90 deg about (1, 0, 0)"
    assert isinstance(link2.value, ast.VectorLit) and link2.value.unit == "mm"
    assert cut(SOURCE, tip.span) == "tip hemisphere radius 10 mm"


def test_urdf_hand(module: ast.Module) -> None:
    (hand,) = items(module, ast.UrdfHandAst)
    assert hand.path == "x.urdf"
    assert cut(SOURCE, hand.path_span) == '"x.urdf"'
    (finger,) = hand.fingers
    assert (finger.name.name, finger.tip_frame) == ("ff", "fftip")
    assert cut(SOURCE, finger.span) == 'finger ff tip_frame "fftip" radius 8 mm'
    assert [p.key.name for p in finger.props] == ["radius"] and finger.rotations == ()
    assert hand.roots == () and hand.joints == ()


PLACED = """hand p from urdf "p.urdf" {
  root at (0, 0, -20) mm rotation 180 deg about (1, 0, 0)
  finger ff tip_frame "ffdistal" offset (0, 0, 40) mm rotation -90 deg about (0, 1, 0) radius 8 mm;
  root rotation [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
  joint ff_j2 { torque [-0.2, 0.2] N*m }
  sensors contact_force
}
"""


def test_a_placed_urdf_hand() -> None:
    (hand,) = parse(PLACED, "p.dex").items
    assert isinstance(hand, ast.UrdfHandAst)
    first, second = hand.roots
    assert cut(PLACED, first.span) == "root at (0, 0, -20) mm rotation 180 deg about (1, 0, 0)"
    assert cut(PLACED, first.position.span) == "(0, 0, -20) mm"
    assert cut(PLACED, first.rotation.span) == "rotation 180 deg about (1, 0, 0)"
    assert second.position is None and cut(PLACED, second.rotation.value.span).startswith("[[1, 0, 0]")
    (finger,) = hand.fingers
    offset, radius = finger.props
    assert (offset.key.name, cut(PLACED, offset.key.span), cut(PLACED, offset.span)) == (
        "offset",
        "offset",
        "offset (0, 0, 40) mm",
    )
    assert (radius.key.name, cut(PLACED, radius.key.span), cut(PLACED, radius.value.span)) == (
        "radius",
        "radius",
        "8 mm",
    )
    (rotation,) = finger.rotations
    assert cut(PLACED, rotation.span) == "rotation -90 deg about (0, 1, 0)"
    (joint,) = hand.joints
    assert joint.name.name == "ff_j2" and [p.key.name for p in joint.props] == ["torque"]
    assert [s.name for s in hand.sensors] == ["contact_force"]


def test_object(module: ast.Module) -> None:
    (obj,) = items(module, ast.ObjectAst)
    assert [s.name for s in obj.shapes] == ["cylinder"]
    assert [p.key.name for p in obj.props] == ["radius", "length", "mass", "com", "at"]
    assert cut(SOURCE, obj.props[2].span) == "mass 50 g"
    assert cut(SOURCE, obj.rotations[0].span) == "rotation 30 deg about (0, 0, 1)"
    assert cut(SOURCE, obj.span).startswith("object peg {") and cut(SOURCE, obj.span)[-1] == "}"


def test_environment(module: ast.Module) -> None:
    (env,) = items(module, ast.EnvAst)
    table, hole = env.parts
    assert (table.kind.name, table.name.name) == ("table", "bench")
    assert [p.key.name for p in table.props] == ["at", "normal", "stiffness", "mu"]
    assert cut(SOURCE, table.props[2].span) == "stiffness 10 N/mm"
    assert [p.key.name for p in hole.props] == ["at", "axis", "diameter", "depth", "chamfer", "at"]
    assert cut(SOURCE, hole.props[-1].span) == "at 45 deg"


def test_grasp(module: ast.Module) -> None:
    (grasp,) = items(module, ast.GraspAst)
    c1, c2 = grasp.contacts
    assert cut(SOURCE, c1.surface.span) == "side(90 deg, 40 mm)"
    assert c2.surface.name.name == "+x"
    model = c1.props[0]
    assert model.key.name == "model" and isinstance(model.value, ast.Ident)
    assert model.value.name == "PF"
    assert [p.key.name for p in c2.props] == ["model", "mu", "mu_n", "fmax"]
    assert cut(SOURCE, c2.span) == "contact f2 on +x(1 mm, 2 mm) model SF mu 0.4 mu_n 2 mm fmax 8 N;"


def test_task_and_statements(module: ast.Module) -> None:
    approach, main = items(module, ast.TaskAst)
    assert [(p.name.name, p.unit) for p in approach.params] == [("h", "mm"), ("t", None)]
    kinds = [type(s).__name__ for s in main.body]
    assert kinds == ["GraspStmt", "CallStmt", "RepeatStmt", "MoveAst", "MoveAst", "MoveAst"]
    grasp, call, repeat = main.body[:3]
    assert cut(SOURCE, grasp.span) == "grasp g1"
    assert cut(SOURCE, call.span) == "approach(40 mm, 2 s)"
    assert cut(SOURCE, repeat.span) == "repeat 3 { approach(1 mm, 1 s); }"
    assert isinstance(repeat.body[0], ast.CallStmt)
    (run,) = items(module, ast.RunAst)
    assert cut(SOURCE, run.span) == "run main()"


def test_free_move(module: ast.Module) -> None:
    move = items(module, ast.TaskAst)[0].body[0]
    assert move.kind.name == "FREE_MOVE"
    motion = move.motion
    assert motion.kind == "translate" and motion.frame.name == "hand"
    assert cut(SOURCE, motion.vector.span) == "(0, 0, -h)"
    law = motion.time_law
    assert law.profile.name == "quintic"
    assert cut(SOURCE, law.duration.span) == "t"
    assert cut(SOURCE, law.steps[0].span) == "10 ms"
    assert cut(SOURCE, move.force.span) == "force weight"
    assert move.sensor is None and move.stiffness is None


def test_guarded_move(module: ast.Module) -> None:
    move = items(module, ast.TaskAst)[1].body[3]
    assert move.kind.name == "GUARDED_MOVE"
    assert [cut(SOURCE, s.span) for s in move.motion.time_law.speeds] == ["5 mm/s"]
    weight, box = move.force.terms
    assert weight.kind == "weight" and box.kind == "box"
    assert [e.name.name for e in box.entries] == ["fx", "fz", "my"]
    assert cut(SOURCE, box.entries[2].span) == "my [-33000, 0] mN*mm"
    cond = move.sensor.condition
    assert isinstance(cond, ast.CondAst) and cond.op == "or"
    first, second = cond.operands
    assert cut(SOURCE, first.span) == "object.fz > 200 mN"
    assert (first.sensor.kind, first.sensor.field.name, first.op) == ("object", "fz", ">")
    assert isinstance(second, ast.CondAst) and second.op == "and"
    finger, joint = second.operands
    assert finger.sensor.kind == "finger" and finger.sensor.finger.name == "f1"
    assert cut(SOURCE, joint.sensor.span) == "joint(f1, 2).torque"
    assert cut(SOURCE, move.sensor.timeout.span) == "6 s"


def test_compliant_move(module: ast.Module) -> None:
    move = items(module, ast.TaskAst)[1].body[4]
    motion = move.motion
    assert motion.kind == "screw" and motion.frame.name == "object"
    assert cut(SOURCE, motion.axis.span) == "(0, 0, 1)"
    assert cut(SOURCE, motion.through.span) == "(0, 0, 0) mm"
    assert cut(SOURCE, motion.angle.span) == "90 deg"
    assert cut(SOURCE, motion.distance.span) == "5 mm"
    _weight, spectrum, wrench = move.force.terms
    assert spectrum.kind == "spectrum" and spectrum.hole.name == "h1"
    assert [e.name.name for e in spectrum.entries] == ["x", "phi_y", "runs"]
    assert wrench.kind == "wrench" and len(wrench.values) == 2
    stiff = move.stiffness
    assert [i.key.name for i in stiff.items] == ["lateral", "angular", "center"]
    assert stiff.into.hole.name == "h1"
    assert [cut(SOURCE, e.span) for e in stiff.into.errors] == ["x 2 mm", "phi_y 1 deg"]


def test_rotate_move(module: ast.Module) -> None:
    move = items(module, ast.TaskAst)[1].body[5]
    motion = move.motion
    assert motion.kind == "rotate"
    assert cut(SOURCE, motion.angle.span) == "30 deg"
    assert cut(SOURCE, motion.axis.span) == "(0, 0, 1)"
    assert motion.time_law.profile.name == "trapezoidal"
    assert cut(SOURCE, motion.time_law.speeds[0].span) == "20 deg/s"
    assert move.force.terms[0].kind == "none"


@pytest.mark.parametrize(
    "text, shape",
    [
        ("1 + 2 * 3", (("+",), ("Number", "Chain"))),
        ("(1 + 2) * 3", (("*",), ("Chain", "Number"))),
        ("-2 mm - 3 mm", (("-",), ("Neg", "Number"))),
        ("a / b * c", (("/", "*"), ("Name", "Name", "Name"))),
        ("1 - 2 + 3 - 4", (("-", "+", "-"), ("Number",) * 4)),
    ],
)
def test_expression_precedence(text: str, shape: tuple[tuple[str, ...], tuple[str, ...]]) -> None:
    expr = parse_expression(text)
    assert isinstance(expr, ast.Chain)
    assert (expr.ops, tuple(type(x).__name__ for x in expr.operands)) == shape


def test_a_long_sum_is_one_flat_chain_and_signs_collapse() -> None:
    expr = parse_expression(" + ".join(["1 mm"] * 5000) + " - 2 mm * 3")
    assert isinstance(expr, ast.Chain) and len(expr.operands) == 5001
    assert expr.ops[-1] == "-" and isinstance(expr.operands[-1], ast.Chain)
    last = expr.upto(5000)
    assert (last.line, last.column, last.end_column) == (1, 1, expr.span.end_column)
    assert isinstance(parse_expression("-" * 999 + "x"), ast.Neg)
    assert isinstance(parse_expression("-" * 1000 + "x"), ast.Name)
    neg = parse_expression("- - - x")
    assert isinstance(neg, ast.Neg) and isinstance(neg.operand, ast.Name) and neg.span.column == 1


def test_expression_forms() -> None:
    vec = parse_expression("(1, 2, 3) mm")
    assert isinstance(vec, ast.VectorLit) and vec.unit == "mm" and len(vec.items) == 3
    lst = parse_expression("[[1, 0], [0, 1]]")
    assert isinstance(lst, ast.ListLit) and all(isinstance(i, ast.ListLit) for i in lst.items)
    paren = parse_expression("(a + b) mm")
    assert isinstance(paren, ast.Paren) and paren.unit == "mm"
    plain = parse_expression("(a + b)")
    assert isinstance(plain, ast.Chain)
    num = parse_expression("1.5e3 N*mm/rad")
    assert num.value == 1500.0 and num.unit == "N*mm/rad"


def test_statements_entry() -> None:
    stmts = parse_statements("grasp g; FREE_MOVE translate (0, 0, 1) mm over 1 s force none")
    assert [type(s).__name__ for s in stmts] == ["GraspStmt", "MoveAst"]


def test_syntax_error_is_source_error() -> None:
    with pytest.raises(SourceErrors) as info:
        parse("task main( {", "bad.dex")
    (err,) = info.value.errors
    assert (err.span.file, err.span.line, err.span.column) == ("bad.dex", 1, 12)
    assert err.source_line == "task main( {"


def test_keywords_are_not_reserved_where_a_name_is_expected() -> None:
    module = parse("const weight = 5 g\nconst linear = 2\n", "k.dex")
    assert [c.name.name for c in module.items] == ["weight", "linear"]


def test_syntax_errors_in_later_items_are_reported_too() -> None:
    text = (
        "const a = 5 mm +\nobject peg {\n  sphere radius 9 mm\n}\n"
        "task main() {\n  FREE_MOVE translate (0, 0, 1) mm force weight\n}\n"
        "task ok() { }\nconst b = (1, 2\n"
    )
    with pytest.raises(SourceErrors) as info:
        parse(text, "m.dex")
    assert [(e.span.line, e.span.column) for e in info.value.errors] == [(2, 8), (6, 36), (9, 16)]
    assert info.value.errors[0].hint == (
        "'object' was read as a name continuing the line above; is that line incomplete?"
    )
    assert info.value.errors[2].source_line == "const b = (1, 2"
