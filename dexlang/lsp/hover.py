"""Hover text (Markdown) for what is under the cursor.

* a **name** shows its definition's source (its first lines), what kind of definition it is,
  where it is defined (``file:line:col``, across ``use`` imports) and, for a constant, its
  value in its units with its dimension (``10 mm``, a length; ``0.01 m`` in SI); for a task
  parameter its dimension; for a finger its hand, joints and fingertip radius (and, in a URDF
  hand, where its fingertip frame sits in its tip link); for a URDF hand where its root link
  sits and which torque limits the program gives, for such a joint its limits;
* a **finger in a grasp's contact** also shows the contact: the surface and its parameters on
  the object, the contact model (report sec. 4.1: P, PF, SF), mu, mu_n and fmax;
* a **unit** shows its dimension and its factor to SI (``N*mm``: a moment, 1 N*mm = 0.001 N·m);
* a **surface**, a **wrench or pose component**, a **sensor field**, a **built-in function**,
  a **move kind** (report sec. 2), a **contact model** and a **use** (the file it imports)
  show what they are.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from dexlang.compiled.ir import HandDef, Transform
from dexlang.completion import describe_component, describe_unit, si_unit
from dexlang.contacts import contact_model, contact_model_names
from dexlang.dimensions import ANGLE, LENGTH, dim_name, display_unit, unit_value
from dexlang.lsp.documents import Checked
from dexlang.lsp.index import Occurrence, Symbol
from dexlang.semantics.definitions import SURFACES
from dexlang.semantics.modules import display_name
from dexlang.semantics.moves import SENSOR_FIELDS
from dexlang.semantics.units import Quantity
from dexlang.semantics.values import fmt
from dexlang.syntax import ast

__all__ = ["MOVE_KINDS", "SOURCE_LINES", "hover_text", "format_quantity"]


#: The three motion types of report sec. 2.
MOVE_KINDS = {
    "FREE_MOVE": "a free move: the object moves unconstrained, no contact with the environment is "
    "expected (motion and force spec; report sec. 2)",
    "GUARDED_MOVE": "a guarded move: a motion in free space under sensor supervision, stopped when its "
    "`until` condition holds (motion, force and sensor spec; report sec. 2)",
    "COMPLIANT_MOVE": "a compliant move: the motion follows an active stiffness under sensor guidance, "
    "for parts mating such as a peg-in-hole insertion (motion, force and stiffness spec; report sec. 2)",
}

#: How many lines of a definition's source a hover shows.
SOURCE_LINES = 8


def _numbers(values: Sequence[float] | np.ndarray, unit: str) -> str:
    factor = unit_value(unit)[0] if unit else 1.0
    return ", ".join(f"{v / factor:g}" for v in values)


def format_quantity(q: Quantity) -> str:
    """A value in its dimension's usual unit: ``10 mm``, ``(0, 0, -145) mm``, ``[0, 550] mN``."""
    value = np.asarray(q.value, dtype=float)
    if q.dim is None or bool(np.any(np.isnan(value))):
        return "unknown"
    unit = display_unit(q.dim)
    suffix = f" {unit}" if unit else ""
    if q.kind == "scalar":
        return fmt(float(value), q.dim)
    if q.kind == "vector":
        return f"({_numbers(value, unit)}){suffix}"
    if q.kind == "list":
        return f"[{_numbers(value, unit)}]{suffix}"
    rows = ", ".join(f"[{_numbers(row, unit)}]" for row in value)
    return f"[{rows}]{suffix}"


def _si(q: Quantity) -> str:
    if q.dim is None or q.kind != "scalar":
        return ""
    si = si_unit(q.dim)
    if not si or display_unit(q.dim) == si:
        return ""
    return f" ({float(q.value):g} {si} in SI)"


def _source(checked: Checked, symbol: Symbol) -> str:
    module = next((m for m in checked.modules if m.file == symbol.span.file), None)
    if module is None:
        return ""
    lines = module.text.split("\n")
    end = min(symbol.span.end_line or symbol.span.line, symbol.span.line + SOURCE_LINES - 1)
    chunk = lines[symbol.span.line - 1 : end]
    if chunk:
        chunk[0] = " " * (symbol.span.column - 1) + chunk[0][symbol.span.column - 1 :]
    more = "\n..." if (symbol.span.end_line or symbol.span.line) > end else ""
    text = "\n".join(chunk).rstrip()
    indent = min((len(x) - len(x.lstrip()) for x in chunk if x.strip()), default=0)
    text = "\n".join(x[indent:] for x in text.split("\n"))
    return f"```dex\n{text}{more}\n```\n"


def _where(symbol: Symbol) -> str:
    return f"defined at `{symbol.name_span}`"


def _symbol_facts(checked: Checked, symbol: Symbol) -> list[str]:
    """What the checker resolved about a definition."""
    defs = checked.analysis.defs if checked.analysis is not None else None
    if symbol.kind == "constant" and defs is not None and symbol.name in defs.consts:
        q = defs.consts[symbol.name]
        if q.dim is None:
            return ["its value has an error"]
        return [f"`{format_quantity(q)}`{_si(q)}: {q.describe()}"]
    if symbol.kind == "parameter":
        unit = symbol.node.unit
        if unit is None:
            return [f"parameter of task `{symbol.container}`, of any dimension"]
        return [f"parameter of task `{symbol.container}`: {dim_name(unit_value(unit)[1])}"]
    if symbol.kind == "finger" and defs is not None:
        return _finger_facts(defs.hands.get(symbol.container or ""), symbol.name)
    if symbol.kind == "hand" and defs is not None and symbol.name in defs.hands:
        hand = defs.hands[symbol.name]
        source = f", from `{display_name(Path(hand.urdf))}`" if hand.urdf else ""
        facts = [
            f"fingers {', '.join(f.name for f in hand.fingers)}{source}; sensors {', '.join(hand.sensors)}"
        ]
        if hand.urdf:
            facts.append(f"root link at {_placement(hand.urdf_root)} in the hand frame")
        if hand.urdf_torque:
            facts.append(f"torque limits from the program for {', '.join(hand.urdf_torque)}")
        return facts
    if symbol.kind == "joint" and defs is not None:
        return _urdf_joint_facts(defs.hands.get(symbol.container or ""), symbol.name)
    return []


def _placement(t: Transform) -> str:
    """``(0, 0, -20) mm, turned 180 deg about (1, 0, 0)``: a transform in the program's units."""
    from scipy.spatial.transform import Rotation  # lazily: only a URDF hand's hover needs it

    text = f"({_numbers(t.position, 'mm')}) mm"
    rotvec = Rotation.from_matrix(t.rotation).as_rotvec()
    angle = float(np.linalg.norm(rotvec))
    if angle > 1e-9:
        axis = ", ".join(f"{v:.4g}" for v in rotvec / angle + 0.0)
        text += f", turned {fmt(angle, ANGLE)} about ({axis})"
    return text


def _urdf_joint_facts(hand: HandDef | None, name: str) -> list[str]:
    """A URDF hand's ``joint NAME { torque .. }``: the limits and the finger it moves."""
    if hand is None or name not in hand.urdf_torque:
        return []
    lo, hi = hand.urdf_torque[name]
    finger = next((k.split(".")[0] for k in hand.sources if k.endswith(f".{name}.torque")), "")
    return [
        f"joint of finger `{finger}` of URDF hand `{hand.name}`: torque limits "
        f"[{lo:g}, {hi:g}] N·m, given here in place of the URDF's effort"
    ]


def _finger_facts(hand: object, name: str) -> list[str]:
    fingers = getattr(hand, "fingers", ())
    finger = next((f for f in fingers if f.name == name), None)
    if finger is None:
        return []
    joints = ", ".join(j.name for j in finger.joints)
    facts = [f"finger of hand `{getattr(hand, 'name', '')}`, tip radius {fmt(finger.tip_radius, LENGTH)}"]
    if joints:
        base = _numbers(finger.base.position, "mm")
        facts.append(f"{len(finger.joints)} joints ({joints}), base at ({base}) mm")
    if isinstance(hand, HandDef) and hand.urdf:
        link = hand.urdf_tip_frames[hand.finger_index(name)]
        facts.append(f"fingertip frame at {_placement(finger.tip_origin)} in URDF link `{link}`")
    return facts


def _contact_facts(checked: Checked, contact: ast.ContactAst) -> list[str]:
    """A grasp's contact: where on the object, which model, friction and force limit."""
    defs = checked.analysis.defs if checked.analysis is not None else None
    if defs is None:
        return []
    for grasp in defs.grasps.values():
        for c in grasp.contacts:
            if c.span != contact.span:
                continue
            obj = defs.object
            dims = {s: d for table in SURFACES.values() for s, d in table.items()}.get(
                c.surface, (LENGTH, LENGTH)
            )
            params = ", ".join(fmt(v, d) for v, d in zip(c.params, dims))
            on = f" of the {obj.shape.value} `{obj.name}`" if obj is not None else ""
            friction = f", mu {c.mu:g}" if c.model != "P" else ""
            friction += f", mu_n {fmt(c.mu_n, LENGTH)}" if c.model == "SF" else ""
            return [
                f"contact of grasp `{grasp.name}` on `{c.surface}({params})`{on}",
                f"model {c.model}: {contact_model(c.model).title}{friction}, fmax {c.f_max:g} N",
            ]
    return []


def _field_text(occurrence: Occurrence) -> str | None:
    sensor = occurrence.parent
    fields = SENSOR_FIELDS.get(sensor.kind, {})
    if occurrence.name not in fields:
        return None
    measured, _, dim = fields[occurrence.name]
    return f"`{sensor.kind}.{occurrence.name}`: {measured.replace('_', ' ')}, {dim_name(dim)}"


def _surface_text(name: str) -> str | None:
    for shape, table in SURFACES.items():
        if name in table:
            du, dv = table[name]
            return f"surface `{name}` of a {shape.value}: `{name}({dim_name(du)}, {dim_name(dv)})`"
    return None


def hover_text(checked: Checked, occurrence: Occurrence) -> str | None:
    """The Markdown shown for an occurrence, or None when there is nothing to say."""
    role = occurrence.role
    if role == "unit":
        text = describe_unit(occurrence.name)
        return f"**{text.split(':')[0]}**:{text.split(':', 1)[1]}" if text else None
    if role == "module":
        target = checked.index.module_target(occurrence)
        return f"module `{occurrence.name}`: `{display_name(target)}`" if target is not None else None
    if role == "surface":
        return _surface_text(occurrence.name)
    if role == "component":
        text = describe_component(occurrence.name)
        return f"`{occurrence.name}`: {text}" if text else None
    if role == "field":
        return _field_text(occurrence)
    if role == "function":
        return f"built-in function `{occurrence.name}`"
    if role == "move":
        return f"`{occurrence.name}`: {MOVE_KINDS[occurrence.name]}"
    if role == "model":
        if occurrence.name not in contact_model_names():
            return None
        return f"contact model `{occurrence.name}`: {contact_model(occurrence.name).title} (report sec. 4.1)"
    symbol = checked.index.resolve(occurrence)
    if symbol is None:
        return None
    facts = _symbol_facts(checked, symbol)
    if isinstance(occurrence.parent, ast.ContactAst):
        facts = _contact_facts(checked, occurrence.parent) + facts
    head = f"**{symbol.kind}** `{symbol.name}` — {_where(symbol)}"
    return _source(checked, symbol) + "\n\n".join([head, *facts])
