"""Completion at a cursor in dexlang source, for every front end (the REPL and ``dex lsp``).

:func:`complete` takes the text, the cursor and a :class:`Scope` (the names the program defines)
and returns what may be typed there.  It knows no terminal and no protocol: the REPL's
prompt_toolkit adapter (:mod:`dexlang.repl.completion`) and the language server
(:mod:`dexlang.lsp`) turn the same :class:`Completion` into their own items.

What is offered comes from the language itself, not from a second grammar:

* **keywords** are the ones the grammar accepts at the cursor: the text before the cursor is
  fed to the real Lark parser (:func:`dexlang.syntax.parser.grammar_parser`, an interactive
  LALR parse) and its accepted terminals are the candidates (after ``mass 50 g`` the other
  properties and ``}``; after ``force weight`` ``+``, ``until``, ``stiffness``).  When the text
  before the cursor does not parse, every keyword is offered;
* **names** fit their place: after ``contact`` and ``finger(`` the hand's fingers, after
  ``on`` the object's surfaces, after ``into`` and ``spectrum(`` the holes, after ``grasp`` in
  a task the grasps, at the start of a statement the tasks, in an expression the constants,
  the enclosing task's parameters and the built-in functions; after ``object.`` and
  ``finger(f1).`` the sensor fields (:data:`~dexlang.semantics.moves.SENSOR_FIELDS`); inside
  ``box { }`` the wrench components not given yet, in ``spectrum(..)`` and ``error ..`` the
  pose components; after ``sensors`` the sensor kinds;
* **units** after a number or a closing bracket: those of the dimension expected there when
  it is known (:func:`expected_dims`: ``mass 5`` a mass, ``over 2`` a time, ``fx [0, 5`` a
  force, ``insert(-2`` the unit of the task's parameter, ``object.fz > 2`` a force), compound
  units among them (``N*mm``, ``N*mm/rad``), the rest of a compound being typed (``N/`` then
  the lengths, for a stiffness), no unit where a plain number is expected (``mu 0.4``), and
  every unit when the dimension is not known (``const a = 5``);
* after ``use`` the stdlib modules, inside ``use "`` the ``.dex`` files and folders (relative
  to :attr:`Scope.base_dir`), inside ``urdf "`` the ``.urdf`` files.

Nothing is offered inside a comment.  A candidate never equals the word already typed.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from functools import cache
from pathlib import Path
from typing import Any

from lark import Token
from lark.exceptions import UnexpectedInput
from msgspec import Struct, field

from dexlang.contacts import contact_model, contact_model_names
from dexlang.dimensions import (
    ANGLE,
    ANGULAR_SPEED,
    ANGULAR_STIFFNESS,
    DIMENSIONLESS,
    FORCE,
    LENGTH,
    LINEAR_SPEED,
    LINEAR_STIFFNESS,
    MASS,
    MOMENT,
    TIME,
    UNITS,
    Dim,
    dim_name,
    display_unit,
    unit_value,
)
from dexlang.semantics.definitions import HOLE_ERROR_AXES, SENSOR_KINDS, SURFACES
from dexlang.semantics.evaluate import FUNCTIONS
from dexlang.semantics.modules import stdlib_modules
from dexlang.semantics.moves import POSE_AXES, SENSOR_FIELDS, WRENCH_AXES
from dexlang.syntax.lexicon import UNIT_NAMES, line_state
from dexlang.syntax.parser import grammar_parser

__all__ = [
    "Candidate",
    "Completion",
    "Scope",
    "complete",
    "expected_dims",
    "keywords",
    "units_of",
    "describe_unit",
    "describe_component",
    "si_unit",
    "path_candidates",
]

Dims = frozenset[Dim]


class Candidate(Struct, frozen=True):
    """One thing that may be typed: ``label`` replaces the word before the cursor.

    ``kind``: keyword, unit, module, file, folder, function, component, field, surface,
    sensor, parameter, finger, or a definition's kind word (constant, hand, object, table,
    hole, grasp, task); ``detail``: a short description (a unit's dimension, a task's
    parameters).
    """

    label: str
    kind: str
    detail: str = ""


class Completion(Struct, frozen=True):
    """The word before the cursor that the candidates replace, and the candidates in order."""

    prefix: str
    candidates: tuple[Candidate, ...] = ()

    @property
    def labels(self) -> list[str]:
        """The candidates' labels, in order."""
        return [c.label for c in self.candidates]


class Scope(Struct, frozen=True):
    """What a program defines, as completion needs it.

    ``kinds``: each defined name with its kind word; ``fingers``: the hand's fingers;
    ``shape``: the object's shape when the program has one object; ``params``: per task the
    unit of each parameter (None when not annotated); ``base_dir``: the folder ``use "..."``
    paths are relative to.
    """

    kinds: Mapping[str, str] = field(default_factory=dict)
    fingers: tuple[str, ...] = ()
    shape: str | None = None
    params: Mapping[str, tuple[tuple[str, str | None], ...]] = field(default_factory=dict)
    base_dir: Path | None = None

    @classmethod
    def of(
        cls, kinds: Mapping[str, str], resolved: Callable[[str], Any], base_dir: Path | None = None
    ) -> Scope:
        """The scope of definitions given by kind, ``resolved(name)`` giving each one's value
        (a :class:`~dexlang.compiled.ir.HandDef`, an ``ObjectDef``, a task's AST, ...)."""
        fingers: list[str] = []
        shapes: list[str] = []
        params: dict[str, tuple[tuple[str, str | None], ...]] = {}
        for name, kind in kinds.items():
            value = resolved(name)
            if value is None:
                continue
            if kind == "hand":
                fingers.extend(f.name for f in value.fingers)
            elif kind == "object":
                shapes.append(value.shape.value)
            elif kind == "task":
                params[name] = tuple((p.name.name, p.unit) for p in value.params)
        return cls(
            dict(kinds),
            tuple(dict.fromkeys(fingers)),
            shapes[0] if len(shapes) == 1 else None,
            params,
            base_dir,
        )


# ---------------------------------------------------------------------- the grammar's words


@cache
def _keyword_terminals() -> dict[str, str]:
    """Terminal name -> keyword, for every word-like string terminal of the grammar."""
    return {
        t.name: t.pattern.value
        for t in grammar_parser().terminals
        if t.pattern.type == "str" and re.fullmatch(r"[A-Za-z_]\w*", t.pattern.value)
    }


def _in_grasp_choice(tokens: list[Any]) -> bool:
    """Whether the tokens end inside the list of ``grasp best of A, B, ...``."""
    k = len(tokens) - 1
    while k >= 0 and tokens[k].type in ("NAME", "COMMA"):
        k -= 1
    return k >= 0 and tokens[k].type == "OF"


def keywords() -> tuple[str, ...]:
    """Every keyword of the language (the grammar's word-like strings), sorted."""
    return tuple(sorted(set(_keyword_terminals().values())))


# ---------------------------------------------------------------------- units


#: The SI unit each named dimension is given in outside the language (outputs, descriptions).
_SI_UNIT: dict[Dim, str] = {
    DIMENSIONLESS: "",
    LENGTH: "m",
    MASS: "kg",
    TIME: "s",
    ANGLE: "rad",
    FORCE: "N",
    MOMENT: "N·m",
    LINEAR_STIFFNESS: "N/m",
    ANGULAR_STIFFNESS: "N·m/rad",
    LINEAR_SPEED: "m/s",
    ANGULAR_SPEED: "rad/s",
}

#: Base dimensions in the order their units are written in a product (``N*mm``, not ``mm*N``).
_PRODUCT_ORDER = (FORCE, MASS, LENGTH, TIME, ANGLE)


def _unit_dim(unit: str) -> Dim | None:
    try:
        return unit_value(unit.replace("·", "*"))[1]
    except KeyError:
        return None


@cache
def _compound_units() -> tuple[str, ...]:
    """Units of one, two or three names (``mm``, ``N*mm``, ``mm/s``, ``N*mm/rad``) of the named
    dimensions; a product is of a named dimension itself and written in :data:`_PRODUCT_ORDER`;
    each dimension's usual unit first."""
    order = {d: i for i, d in enumerate(_PRODUCT_ORDER)}
    names = list(UNITS)
    made = list(names)
    dim = {u: UNITS[u][1] for u in names}
    for a in names:
        for b in names:
            made.append(f"{a}/{b}")
            if order[dim[a]] < order[dim[b]] and dim[a] * dim[b] in _SI_UNIT:  # N*mm, not mN*ms
                made.append(f"{a}*{b}")
                made.extend(f"{a}*{b}/{c}" for c in names if dim[c] not in (dim[a], dim[b]))
    usual = {display_unit(d) for d in _SI_UNIT}
    kept = [u for u in made if _unit_dim(u) in _SI_UNIT and _unit_dim(u) != DIMENSIONLESS]
    return tuple(sorted(dict.fromkeys(kept), key=lambda u: (u not in usual, u.count("*") + u.count("/"))))


def units_of(dims: Iterable[Dim] | None) -> list[str]:
    """Units of the given dimensions (each one's usual unit first); None: every simple unit
    and the usual compound ones (``N*mm``, ``N/mm``, ``N*mm/rad``, ``mm/s``, ``deg/s``)."""
    if dims is None:
        usual = [display_unit(d) for d in _SI_UNIT if "*" in display_unit(d) or "/" in display_unit(d)]
        return list(UNIT_NAMES) + usual
    wanted = set(dims)
    return [u for u in _compound_units() if _unit_dim(u) in wanted]


def si_unit(dim: Dim) -> str | None:
    """The SI unit values of a named dimension are given in (``N·m`` for a moment), else None."""
    return _SI_UNIT.get(dim)


def describe_unit(unit: str) -> str | None:
    """A unit in words: ``N*mm: a moment, 1 N*mm = 0.001 N·m``; None for an unknown unit."""
    try:
        factor, dim = unit_value(unit.replace("·", "*"))
    except KeyError:
        return None
    noun = dim_name(dim).split(" (")[0]
    si = _SI_UNIT.get(dim)
    if si is None:
        return f"{unit}: {noun}"
    return f"{unit}: {noun}, 1 {unit} = {factor:g} {si}"


# ---------------------------------------------------------------------- tokens

_OPEN = {"LPAR": "RPAR", "LSQB": "RSQB", "LBRACE": "RBRACE"}
_CLOSE = {v: k for k, v in _OPEN.items()}
_OPS = ("PLUS", "MINUS", "STAR", "SLASH")
_OPERAND_END = ("NUMBER", "NAME", "UNIT", "RPAR", "RSQB")
_MOVE_KINDS = ("FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE")
_MOTIONS = ("TRANSLATE", "ROTATE", "SCREW")


class _Parsed(Struct):
    """The tokens before the cursor under one start symbol, and what the grammar accepts next
    (None: the text does not parse, every keyword may follow)."""

    start: str
    tokens: list[Token]
    accepts: set[str] | None


def _lex(text: str) -> list[Token]:
    """Tokens of text that does not parse (the lexer alone, skipping characters it cannot read).

    Without the parser's context a unit name where a name was meant lexes as a unit; such
    tokens are names again unless they follow a number or a bracket.
    """
    parser = grammar_parser()
    tokens: list[Token] = []
    rest = text
    while rest:
        try:
            tokens.extend(parser.lex(rest))
            break
        except UnexpectedInput as exc:
            # keep what lexed before the unreadable character, then go on after it
            at = exc.pos_in_stream or 0
            tokens.extend(parser.lex(rest[:at]))
            rest = rest[at + 1 :]
    for i, tok in enumerate(tokens):
        if tok.type == "UNIT" and (i == 0 or tokens[i - 1].type not in ("NUMBER", "RPAR", "RSQB")):
            tokens[i] = Token("NAME", str(tok))
    return tokens


def _parse(head: str, start: str) -> _Parsed | None:
    """Feed ``head`` to the grammar's interactive parser; None when it does not parse."""
    interactive = grammar_parser().parse_interactive(head, start=start)
    tokens: list[Token] = []
    try:
        for tok in interactive.iter_parse():
            tokens.append(tok)
    except UnexpectedInput:
        return None
    return _Parsed(start, tokens, set(interactive.accepts()))


def _match_open(tokens: list[Token], close: int) -> int:
    """Index of the bracket that the closing bracket at ``close`` closes (0 if none)."""
    depth = 0
    for j in range(close, -1, -1):
        if tokens[j].type in _CLOSE:
            depth += 1
        elif tokens[j].type in _OPEN:
            depth -= 1
            if depth == 0:
                return j
    return 0


def _enclosing(tokens: list[Token], end: int) -> tuple[int | None, int]:
    """The innermost bracket still open before index ``end`` and how many commas of its own
    come after it (the argument index); (None, commas at the top) when no bracket is open."""
    depth, commas = 0, 0
    for j in range(end - 1, -1, -1):
        kind = tokens[j].type
        if kind in _CLOSE:
            depth += 1
        elif kind in _OPEN:
            if depth == 0:
                return j, commas
            depth -= 1
        elif kind == "COMMA" and depth == 0:
            commas += 1
    return None, commas


def _ends_operand(tokens: list[Token], k: int) -> bool:
    return k >= 0 and tokens[k].type in _OPERAND_END


def _operand_start(tokens: list[Token], j: int) -> int:
    """The first token of the operand whose last token is ``tokens[j]``."""
    if tokens[j].type == "UNIT" and j > 0:
        j -= 1
    if tokens[j].type in _CLOSE:
        j = _match_open(tokens, j)
        if tokens[j].type == "LPAR" and j > 0 and tokens[j - 1].type == "NAME":  # a call
            j -= 1
    return j


def _chain_start(tokens: list[Token], j: int) -> tuple[int, bool]:
    """From the operand starting at ``j``, the first token of the whole expression, and
    whether the operand is a factor of a product or quotient (its dimension is then unknown)."""
    product = False
    while True:
        while j > 0 and tokens[j - 1].type in ("PLUS", "MINUS") and not _ends_operand(tokens, j - 2):
            j -= 1  # unary signs
        if j > 1 and tokens[j - 1].type in _OPS and _ends_operand(tokens, j - 2):
            product = product or tokens[j - 1].type in ("STAR", "SLASH")
            j = _operand_start(tokens, j - 2)
            continue
        return j, product


# ---------------------------------------------------------------------- expected dimensions

#: The dimension of the value after each keyword (where it does not depend on the context).
_KEYWORD_DIMS: dict[str, Dims] = {
    word: frozenset({dim})
    for word, dim in {
        "mass": MASS,
        "com": LENGTH,
        "radius": LENGTH,
        "length": LENGTH,
        "size": LENGTH,
        "semi_axes": LENGTH,
        "normal": DIMENSIONLESS,
        "axis": DIMENSIONLESS,
        "limits": ANGLE,
        "torque": MOMENT,
        "stiffness": LINEAR_STIFFNESS,
        "mu": DIMENSIONLESS,
        "mu_n": LENGTH,
        "diameter": LENGTH,
        "depth": LENGTH,
        "chamfer": LENGTH,
        "fmax": FORCE,
        "link": LENGTH,
        "offset": LENGTH,
        "about": DIMENSIONLESS,
        "through": LENGTH,
        "translate": LENGTH,
        "rotate": ANGLE,
        "angle": ANGLE,
        "distance": LENGTH,
        "over": TIME,
        "timeout": TIME,
        "repeat": DIMENSIONLESS,
        "lateral": LINEAR_STIFFNESS,
        "angular": ANGULAR_STIFFNESS,
        "center": LENGTH,
        "diagonal": LINEAR_STIFFNESS,
    }.items()
}

#: Argument dimensions of the built-in functions whose argument has one.
_FUNCTION_ARGS: dict[str, Dim] = {
    "sin": ANGLE,
    "cos": ANGLE,
    "tan": ANGLE,
    "asin": DIMENSIONLESS,
    "acos": DIMENSIONLESS,
    "atan": DIMENSIONLESS,
}

_SPEEDS = frozenset({LINEAR_SPEED, ANGULAR_SPEED})


def _keyword(tok: Token) -> str | None:
    """The keyword a token is, or None (names, numbers, punctuation)."""
    return _keyword_terminals().get(tok.type)


def _motion(tokens: list[Token], end: int) -> str | None:
    """The motion kind (translate, rotate, screw) of the move being written before ``end``."""
    for j in range(end - 1, -1, -1):
        kind = tokens[j].type
        if kind in _MOVE_KINDS:
            following = tokens[j + 1].type if j + 1 < len(tokens) else ""
            return following.lower() if following in _MOTIONS else None
        if kind in ("LBRACE", "RBRACE"):
            return None
    return None


def _pose_dim(name: str) -> Dims | None:
    if name not in POSE_AXES:
        return frozenset({DIMENSIONLESS}) if name == "runs" else None
    return frozenset({LENGTH if name in ("x", "y", "z") else ANGLE})


def _entry_dims(tokens: list[Token], key: int) -> Dims | None:
    """The value after an entry name (``fx`` in a box, ``phi_y`` in a spectrum or an error)."""
    name = str(tokens[key])
    opened, _ = _enclosing(tokens, key)
    if opened is not None and opened > 0:
        container = tokens[opened - 1].type
        if tokens[opened].type == "LBRACE" and container == "BOX":
            return (
                frozenset({FORCE if WRENCH_AXES.index(name) < 3 else MOMENT}) if name in WRENCH_AXES else None
            )
        if tokens[opened].type == "LPAR" and container == "SPECTRUM":
            return _pose_dim(name)
    for j in range(key - 1, -1, -1):
        if tokens[j].type == "ERROR":
            return _pose_dim(name)
        if tokens[j].type in _MOVE_KINDS or tokens[j].type in _OPEN:
            break
    return None


def _sensor_dims(tokens: list[Token], cmp: int) -> Dims | None:
    """The threshold of a comparison: the dimension of the sensor field before ``cmp``."""
    if cmp < 3 or tokens[cmp - 2].type != "DOT":
        return None
    field_name = str(tokens[cmp - 1])
    kind = tokens[cmp - 3].type
    if kind == "RPAR":
        kind = tokens[_match_open(tokens, cmp - 3) - 1].type
    fields = SENSOR_FIELDS.get(kind.lower())
    if fields is None or field_name not in fields:
        return None
    return frozenset({fields[field_name][2]})


def _at_dims(tokens: list[Token], at: int) -> Dims:
    """After ``at``: a chamfer's angle, a move's speed, or else a position."""
    if _ends_operand(tokens, at - 1):
        start, _ = _chain_start(tokens, _operand_start(tokens, at - 1))
        if start > 0 and tokens[start - 1].type == "CHAMFER":
            return frozenset({ANGLE})
    motion = _motion(tokens, at)
    if motion == "translate":
        return frozenset({LINEAR_SPEED})
    if motion == "rotate":
        return frozenset({ANGULAR_SPEED})
    if motion == "screw":
        return _SPEEDS
    return frozenset({LENGTH})


def _step_dims(tokens: list[Token], step: int) -> Dims:
    """A sampling step: a time, or a distance along the path (a length or an angle)."""
    motion = _motion(tokens, step)
    along = {"translate": {LENGTH}, "rotate": {ANGLE}}.get(motion or "", {LENGTH, ANGLE})
    return frozenset({TIME} | along)


def _call_dims(tokens: list[Token], opened: int, index: int, scope: Scope) -> Dims | None:
    """An argument of ``NAME(...)``: a surface's parameter, a function's, a task's."""
    callee = tokens[opened - 1]
    name = str(callee)
    if callee.type == "FACE":
        return frozenset({LENGTH}) if index < 2 else None
    if opened > 1 and tokens[opened - 2].type == "ON":
        dims = {s: d for table in SURFACES.values() for s, d in table.items()}.get(name)
        return frozenset({dims[index]}) if dims is not None and index < 2 else None
    if name in _FUNCTION_ARGS:
        return frozenset({_FUNCTION_ARGS[name]})
    params = scope.params.get(name)
    if params is not None and index < len(params) and params[index][1] is not None:
        dim = _unit_dim(params[index][1] or "")
        return frozenset({dim}) if dim is not None else None
    return None


def _in_brackets(tokens: list[Token], before: int, scope: Scope) -> Dims | None:
    """A value right after ``(``, ``[`` or ``,`` (at index ``before``)."""
    opened, index = _enclosing(tokens, before + 1)
    if opened is None or tokens[opened].type == "LBRACE":  # a comma between clause values:
        # `at 5 mm/s, 20 deg/s`, `step 5 ms, 1 mm`, `diagonal A, B` (in a block, or at the top)
        if tokens[before].type != "COMMA" or not _ends_operand(tokens, before - 1):
            return None
        start, _ = _chain_start(tokens, _operand_start(tokens, before - 1))
        governing = tokens[start - 1].type if start > 0 else ""
        return {
            "AT": _SPEEDS,
            "STEP": _step_dims(tokens, start - 1),
            "DIAGONAL": frozenset({ANGULAR_STIFFNESS}),
        }.get(governing)
    bracket = tokens[opened].type
    callee = tokens[opened - 1].type if opened > 0 else ""
    if bracket == "LPAR" and callee in ("NAME", "FACE"):
        return _call_dims(tokens, opened, index, scope)
    if bracket == "LPAR" and callee == "WRENCH":
        return frozenset({FORCE if index == 0 else MOMENT})
    if bracket == "LPAR" and callee in ("JOINT", "SPECTRUM", "FINGER"):
        return frozenset({DIMENSIONLESS}) if callee == "JOINT" and index == 1 else None
    start, product = _chain_start(tokens, opened)  # a vector, list or parenthesis: its value's
    return None if product else _value_dims(tokens, start, scope, nested=True)


def _value_dims(tokens: list[Token], start: int, scope: Scope, *, nested: bool) -> Dims | None:
    """The dimensions of the value starting at ``tokens[start]``, from what comes before it;
    ``nested``: the value asked about is inside brackets within it (a vector's component)."""
    if start == 0:
        return None
    before = tokens[start - 1]
    kind = before.type
    if kind in ("COMMA", "LPAR", "LSQB"):
        return _in_brackets(tokens, start - 1, scope)
    if kind == "NAME":
        return _entry_dims(tokens, start - 1)
    if kind == "CMP":
        return _sensor_dims(tokens, start - 1)
    if kind == "AT":
        return _at_dims(tokens, start - 1)
    if kind == "STEP":
        return _step_dims(tokens, start - 1)
    if kind in ("ROTATION", "TURN"):
        return frozenset({DIMENSIONLESS if nested else ANGLE})
    word = _keyword(before)
    return _KEYWORD_DIMS.get(word) if word is not None else None


def _dims_after(tokens: list[Token], scope: Scope) -> Dims | None:
    """The dimensions of the value whose last token (a number or a bracket) ends ``tokens``."""
    if not tokens:
        return None
    start, product = _chain_start(tokens, _operand_start(tokens, len(tokens) - 1))
    if product:
        return None
    return _value_dims(tokens, start, scope, nested=tokens[-1].type in _CLOSE)


def expected_dims(text: str, cursor: int, scope: Scope | None = None) -> frozenset[Dim] | None:
    """The dimensions the number (or bracketed value) just before ``cursor`` may have, from its
    place in the program: ``{LENGTH}`` after ``radius 10``; None when the place does not say."""
    head = text[:cursor]
    parsed = _parse(head, "start") or _parse(head, "statements")
    tokens = parsed.tokens if parsed is not None else _lex(head)
    return _dims_after(tokens, scope or Scope())


# ---------------------------------------------------------------------- names by place


def _names(scope: Scope, kind: str, detail: Callable[[str], str] | None = None) -> list[Candidate]:
    return [Candidate(n, kind, detail(n) if detail else kind) for n, k in scope.kinds.items() if k == kind]


def _task_detail(scope: Scope) -> Callable[[str], str]:
    def signature(name: str) -> str:
        params = ", ".join(p if u is None else f"{p}: {u}" for p, u in scope.params.get(name, ()))
        return f"task {name}({params})"

    return signature


def _local_params(tokens: list[Token]) -> list[Candidate]:
    """The parameters of the task whose body the tokens end in (``task NAME(a: mm, b) {``)."""
    depth = 0
    for j in range(len(tokens) - 1, -1, -1):
        kind = tokens[j].type
        if kind == "RBRACE":
            depth += 1
        elif kind == "LBRACE":
            if depth == 0 and j > 0 and tokens[j - 1].type == "RPAR":
                opened = _match_open(tokens, j - 1)
                if opened >= 2 and tokens[opened - 2].type == "TASK":
                    inside = tokens[opened + 1 : j - 1]
                    return [
                        Candidate(str(t), "parameter", f"parameter of {tokens[opened - 1]}")
                        for i, t in enumerate(inside)
                        if t.type == "NAME" and (i == 0 or inside[i - 1].type == "COMMA")
                    ]
            depth = max(0, depth - 1)
    return []


def _given(tokens: list[Token], opened: int) -> set[str]:
    """Entry names already given since the bracket at ``opened`` (``box { fx .. fz ..``)."""
    out, depth = set(), 0
    for j in range(opened + 1, len(tokens)):
        kind = tokens[j].type
        depth += 1 if kind in _OPEN else -1 if kind in _CLOSE else 0
        if (
            depth == 0
            and kind == "NAME"
            and tokens[j - 1].type in ("LBRACE", "COMMA", "ERROR", *_OPERAND_END)
        ):
            out.add(str(tokens[j]))
    return out


def _expects_key(tokens: list[Token], opened: int) -> bool:
    """Inside ``box {``, ``spectrum(`` or an ``error`` list: is an entry's name due next (and
    not its value)?  Entries are ``NAME value``, so it is when no name waits for its value."""
    j = len(tokens) - 1
    if j == opened or tokens[j].type == "COMMA":
        return True
    if tokens[j].type in _OPS:
        return False
    if tokens[j].type == "NAME" and tokens[j - 1].type in ("LBRACE", "LPAR", "COMMA", "ERROR"):
        return False  # the name just given waits for its value
    return _ends_operand(tokens, j)


def _entry_candidates(tokens: list[Token]) -> list[Candidate] | None:
    """Component names inside ``box {``, ``spectrum(HOLE,`` and after ``error``; None elsewhere."""
    opened, _ = _enclosing(tokens, len(tokens))
    if opened is not None and opened > 0:
        container = tokens[opened - 1].type
        if container == "BOX" and tokens[opened].type == "LBRACE":
            if not _expects_key(tokens, opened):
                return None
            given = _given(tokens, opened)
            return [
                Candidate(a, "component", describe_component(a) or "") for a in WRENCH_AXES if a not in given
            ]
        if container == "SPECTRUM" and _enclosing(tokens, len(tokens))[1] >= 1:
            if not _expects_key(tokens, opened):
                return None
            given = _given(tokens, opened)
            names = [*POSE_AXES, "runs"]
            return [Candidate(a, "component", describe_component(a) or "") for a in names if a not in given]
    for j in range(len(tokens) - 1, -1, -1):
        if tokens[j].type == "ERROR":  # `error x 1 mm, phi_y 2 deg`: a name after `error` and commas
            if tokens[-1].type not in ("ERROR", "COMMA"):
                return None
            given = _given(tokens, j)
            return [
                Candidate(a, "component", describe_component(a) or "")
                for a in HOLE_ERROR_AXES
                if a not in given
            ]
        if tokens[j].type in _MOVE_KINDS or tokens[j].type in _OPEN or tokens[j].type in _CLOSE:
            break
    return None


def describe_component(name: str) -> str | None:
    """A component of a force box, a spectrum or an insertion error in words (None: no component)."""
    if name in WRENCH_AXES:
        if WRENCH_AXES.index(name) < 3:
            return f"force along {name[1]} of the wrench on the object (N)"
        return f"moment about {name[1]} of the wrench on the object (N·m)"
    if name == "runs":
        return "number of simulator runs (a plain number)"
    if name in ("x", "y", "z"):
        return f"position error along {name} (a length)"
    if name in POSE_AXES:
        return f"rotation error about {name[-1]} (an angle)"
    return None


def _sensor_fields(tokens: list[Token]) -> list[Candidate] | None:
    """After ``object.``, ``finger(F).`` and ``joint(F, N).``: the sensor's fields."""
    if len(tokens) < 2 or tokens[-1].type != "DOT":
        return None
    kind = tokens[-2].type
    if kind == "RPAR":
        kind = tokens[_match_open(tokens, len(tokens) - 2) - 1].type
    fields = SENSOR_FIELDS.get(kind.lower())
    if fields is None:
        return None
    return [Candidate(name, "field", dim_name(dim)) for name, (_s, _c, dim) in fields.items()]


def _surfaces(scope: Scope) -> list[Candidate]:
    tables = [t for shape, t in SURFACES.items() if scope.shape in (None, shape.value)]
    out = {}
    for table in tables:
        for name, (du, dv) in table.items():
            if re.fullmatch(r"\w+", name):
                out[name] = Candidate(name, "surface", f"{name}({dim_name(du)}, {dim_name(dv)})")
    return list(out.values())


def _role_names(parsed: _Parsed, scope: Scope) -> list[Candidate]:
    """The names that fit the place the tokens end in."""
    tokens, accepts = parsed.tokens, parsed.accepts
    if accepts is not None and "NAME" not in accepts:
        return []
    last = tokens[-1].type if tokens else ""
    before = tokens[-2].type if len(tokens) > 1 else ""
    fields = _sensor_fields(tokens)
    if fields is not None:
        return fields
    entries = _entry_candidates(tokens)
    if entries is not None:
        return entries
    in_block = _enclosing(tokens, len(tokens))[0] is not None or parsed.start == "statements"
    if last == "CONTACT" or (last == "LPAR" and before in ("FINGER", "JOINT")):
        return [Candidate(f, "finger", "finger of the hand") for f in scope.fingers]
    if last == "ON":
        return _surfaces(scope)
    if last == "MODEL":
        return [Candidate(m, "model", contact_model(m).title) for m in contact_model_names()]
    if last == "INTO" or (last == "LPAR" and before == "SPECTRUM"):
        return _names(scope, "hole")
    if last == "GRASP":
        return _names(scope, "grasp") if in_block else []
    if last == "OF" or (last == "COMMA" and _in_grasp_choice(tokens)):
        return _names(scope, "grasp")  # `grasp best of A, B`
    if last == "RUN":
        return _names(scope, "task", _task_detail(scope))
    if last == "SENSORS" or (last == "COMMA" and any(t.type == "SENSORS" for t in tokens[-20:])):
        return [Candidate(s, "sensor", "sensor kind") for s in SENSOR_KINDS]
    opened = _enclosing(tokens, len(tokens))[0]
    in_params = opened is not None and opened >= 2 and tokens[opened - 2].type == "TASK"
    if in_params or last in ("TASK", "HAND", "OBJECT", "CONST", "TABLE", "HOLE", "FINGER", "JOINT"):
        return []  # a new name
    if accepts is not None and accepts & set(_MOVE_KINDS):
        return _names(scope, "task", _task_detail(scope))  # the start of a statement: a call
    expression = [
        *_local_params(tokens),
        *_names(scope, "constant"),
        *(Candidate(f, "function", "built-in function") for f in FUNCTIONS),
    ]
    if accepts is None:  # the text before does not parse: every name
        kinds = sorted(set(scope.kinds.values()) - {"constant"})
        return expression + [c for k in kinds for c in _names(scope, k)]
    return expression


# ---------------------------------------------------------------------- files

_STRING_START = re.compile(r'\b(use|urdf)\s+"([^"\n]*)$')


def path_candidates(base: Path, partial: str, suffix: str) -> tuple[str, list[Candidate]]:
    """Files ending in ``suffix`` and folders that complete the path ``partial`` (relative to
    ``base``): (the last part of ``partial``, the candidates replacing it)."""
    folder, _, stem = partial.rpartition("/")
    where = (base / folder) if folder else base
    try:
        entries = sorted(where.iterdir())
    except OSError:
        return stem, []
    out = []
    for entry in entries[:500]:
        if entry.name.startswith(".") or not entry.name.startswith(stem) or entry.name == stem:
            continue
        if entry.is_dir():
            out.append(Candidate(entry.name + "/", "folder"))
        elif entry.name.endswith(suffix):
            out.append(Candidate(entry.name, "file"))
    return stem, out


# ---------------------------------------------------------------------- completing

_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*$")
_USE = re.compile(r"(?:^|[\s;{}])use\s+([A-Za-z_][A-Za-z0-9_.]*)?$")
_UNIT_PART = "(?:" + "|".join(sorted(UNIT_NAMES, key=len, reverse=True)) + ")"
_UNIT_TAIL = re.compile(
    r"(?:(?<![\w.])(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?|[)\]])\s*"
    rf"((?:{_UNIT_PART}[*/·])*)([A-Za-z]*)$"
)


def _filtered(candidates: Iterable[Candidate], prefix: str) -> list[Candidate]:
    """Candidates that start with ``prefix`` and are longer, first of each label kept."""
    seen: set[str] = set()
    out = []
    for c in candidates:
        if c.label.startswith(prefix) and c.label != prefix and c.label not in seen:
            seen.add(c.label)
            out.append(c)
    return out


def _unit_candidates(sofar: str, dims: Dims | None) -> list[Candidate]:
    """Units after a number; ``sofar``: the complete parts of a compound typed (``N*``)."""
    if sofar:
        written = sofar.replace("·", "*")
        full = units_of(dims) if dims is not None else []

        def fits(u: str) -> bool:
            unit = written + u
            return (
                dims is None
                or _unit_dim(unit) in dims
                or any(f == unit or f.startswith((unit + "*", unit + "/")) for f in full)
            )

        return [Candidate(u, "unit", describe_unit(f"{sofar}{u}") or "") for u in UNIT_NAMES if fits(u)]
    return [Candidate(u, "unit", describe_unit(u) or "") for u in units_of(dims)]


def _keyword_candidates(accepts: set[str] | None) -> list[Candidate]:
    terminals = _keyword_terminals()
    if accepts is None:
        return [Candidate(k, "keyword") for k in keywords()]
    return [Candidate(terminals[t], "keyword") for t in sorted(accepts, key=str) if t in terminals]


def _after_number(parsed: _Parsed, scope: Scope, sofar: str, word: str) -> list[Candidate] | None:
    """Units (and what else may follow) after a number; None when no unit fits the place."""
    if parsed.accepts is not None and "UNIT" not in parsed.accepts and not sofar:
        return None
    dims = _dims_after(parsed.tokens, scope)
    if dims == {DIMENSIONLESS}:
        return None
    units = _filtered(_unit_candidates(sofar, dims), word)
    if sofar or (dims is not None and units):
        return units
    if not units and word:
        return None
    return units + _keyword_candidates(parsed.accepts)


def complete(text: str, cursor: int, scope: Scope, *, starts: tuple[str, ...] = ("start",)) -> Completion:
    """What may be typed at ``cursor`` (an index into ``text``), given the program's ``scope``.

    ``starts``: the grammar's start symbols the text may be (``start`` for a file; the REPL
    also takes ``statements``).
    """
    before = text[:cursor]
    line = before.rpartition("\n")[2]
    state = line_state(line)
    if state == "comment":
        return Completion("")
    if state == "string":
        match = _STRING_START.search(line)
        if match is None or scope.base_dir is None:
            return Completion("")
        stem, paths = path_candidates(
            scope.base_dir, match.group(2), ".dex" if match[1] == "use" else ".urdf"
        )
        return Completion(stem, tuple(paths))
    use = _USE.search(before)
    if use is not None:
        typed = use.group(1) or ""
        return Completion(typed, tuple(_filtered((Candidate(m, "module") for m in stdlib_modules()), typed)))
    word_match = _WORD.search(before)
    word = word_match.group(0) if word_match else ""
    head = before[: len(before) - len(word)]
    unit = _UNIT_TAIL.search(before)
    found: list[Candidate] = []
    for parsed in _parsings(head, starts, unit):
        if parsed.tokens and parsed.tokens[-1].type == "COLON":  # a parameter's unit: `task t(h: mm)`
            found += _unit_candidates("", None)
            continue
        if unit is not None:
            units = _after_number(parsed, scope, unit.group(1), unit.group(2))
            if units is not None:
                found += units
                continue
        found += _role_names(parsed, scope) + _keyword_candidates(parsed.accepts)
    return Completion(word, tuple(_filtered(found, word)))


def _parsings(head: str, starts: tuple[str, ...], unit: re.Match[str] | None) -> list[_Parsed]:
    """The text before the word being typed under each start symbol it parses as (before a
    compound unit's parts, the text before the unit); the lexer's tokens when none parses."""
    if unit is not None and unit.group(1):
        head = head[: len(head) - len(unit.group(1))]
    parsed = [p for p in (_parse(head, s) for s in starts) if p is not None]
    return parsed or [_Parsed(starts[0], _lex(head), None)]
