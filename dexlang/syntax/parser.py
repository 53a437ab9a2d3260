"""The dexlang parser: Lark (LALR, contextual lexer) straight into :mod:`dexlang.syntax.ast`.

The grammar is ``grammar/dexlang.lark`` found through :func:`dexlang.resources.grammar_dir`.
Parse errors become :class:`~dexlang.errors.SourceErrors` holding one
:class:`~dexlang.errors.SourceError` with the place, the offending line, a caret, what was
expected in words and a hint when a likely fix is known.

Bounded work for any input: a text longer than :data:`~dexlang.limits.MAX_SOURCE_SIZE` is
refused before parsing; brackets ``( [ {`` nested deeper than
:data:`~dexlang.limits.MAX_NESTING` are refused at the bracket that goes too deep (counted by
the lexer, so the parse stops there).  Lark's LALR parser keeps its own stack, and the AST is
built from Lark's tree with an explicit stack too, reading a run of ``+``/``-`` (or ``*``/``/``)
as one :class:`~dexlang.syntax.ast.Chain` and a run of unary signs as at most one
:class:`~dexlang.syntax.ast.Neg`: no input can exhaust Python's recursion limit, and what is
left nested in the AST is bounded by the bracket depth.  Lines are
:func:`dexlang.source.split_lines` lines, as Lark counts them.
"""

from __future__ import annotations

import re
import threading
from functools import cache
from typing import Any

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from dexlang.errors import SourceError, SourceErrors, SourceSpan
from dexlang.limits import MAX_NESTING, MAX_SOURCE_SIZE
from dexlang.resources import grammar_dir
from dexlang.source import SourceName, line_text, printable, split_lines
from dexlang.syntax import ast
from dexlang.syntax.lexicon import (
    UNIT_NAMES,
    bracket_balance,
    describe_terminal,
    unclosed_bracket,
    without_comment,
)

__all__ = ["parse", "parse_statements", "parse_expression", "describe_token", "grammar_parser", "too_large"]

_LOCK = threading.Lock()


def _span(file: str, meta: Any) -> SourceSpan:
    return SourceSpan(file, meta.line, meta.column, meta.end_line, meta.end_column)


def _ident(file: str, tok: Token) -> ast.Ident:
    return ast.Ident(str(tok), _span(file, tok))


def _unit(tok: Token | None) -> str | None:
    return None if tok is None else str(tok).replace("·", "*")


#: Lark rules that chain left-associatively, with their operator and precedence level.
_CHAINS = {"add": ("+", "sum"), "sub": ("-", "sum"), "mul": ("*", "product"), "div": ("/", "product")}


class _Frame:
    """One tree node being built: its children (flattened for chains), those built so far and
    how to build the node from them."""

    __slots__ = ("build", "built", "children", "meta", "next")

    def __init__(self, build: Any, meta: Any, children: list) -> None:
        self.build = build
        self.meta = meta
        self.children = children
        self.built: list = []
        self.next = 0


class _Builder:
    """Builds AST nodes from Lark's parse tree, with the positions Lark propagated.

    Each rule ``r`` of the grammar has a method ``r(meta, children)``; :meth:`transform` calls
    them bottom-up with an explicit stack, so that no depth of the tree recurses in Python.
    """

    file = "<input>"

    def __init__(self) -> None:
        self._methods: dict[str, Any] = {}

    def transform(self, root: Any) -> Any:
        """The AST of a parse tree (node by node, bottom-up, without recursion)."""
        if not isinstance(root, Tree):
            return root
        stack = [self._frame(root)]
        while True:
            frame = stack[-1]
            if frame.next < len(frame.children):
                child = frame.children[frame.next]
                frame.next += 1
                if isinstance(child, Tree):
                    stack.append(self._frame(child))
                else:
                    frame.built.append(child)
                continue
            stack.pop()
            node = frame.build(frame.meta, frame.built)
            if not stack:
                return node
            stack[-1].built.append(node)

    def _frame(self, tree: Tree) -> _Frame:
        """The frame of ``tree``; a chain's whole left spine, or a run of signs, is one frame."""
        rule = str(tree.data)
        if rule in _CHAINS:
            return self._chain_frame(tree, _CHAINS[rule][1])
        if rule == "neg":
            signs, inner = 0, tree
            while isinstance(inner, Tree) and inner.data == "neg":
                signs, inner = signs + 1, inner.children[0]
            return _Frame(self._signs(signs % 2 == 1), tree.meta, [inner])
        method = self._methods.get(rule)
        if method is None:
            method = self._methods[rule] = getattr(self, rule)
        return _Frame(method, tree.meta, list(tree.children))

    def _chain_frame(self, tree: Tree, level: str) -> _Frame:
        ops: list[str] = []
        rights: list[Any] = []
        node: Any = tree
        while isinstance(node, Tree) and _CHAINS.get(str(node.data), ("", ""))[1] == level:
            ops.append(_CHAINS[str(node.data)][0])
            rights.append(node.children[1])
            node = node.children[0]
        ops.reverse()
        rights.reverse()
        chain_ops = tuple(ops)

        def build(meta: Any, operands: list) -> ast.Chain:
            return ast.Chain(chain_ops, tuple(operands), self._s(meta))

        return _Frame(build, tree.meta, [node, *rights])

    def _signs(self, odd: bool) -> Any:
        def build(meta: Any, c: list) -> ast.Expr:
            return ast.Neg(c[0], self._s(meta)) if odd else c[0]

        return build

    def _s(self, meta: Any) -> SourceSpan:
        return _span(self.file, meta)

    def _i(self, tok: Token) -> ast.Ident:
        return _ident(self.file, tok)

    # ---------------------------------------------------------------- top level
    def start(self, meta: Any, c: list) -> tuple:
        return tuple(x for x in c if x is not None and not isinstance(x, Token))

    def use_std(self, meta: Any, c: list) -> ast.Use:
        return ast.Use(".".join(str(t) for t in c), False, self._s(meta))

    def use_file(self, meta: Any, c: list) -> ast.Use:
        return ast.Use(str(c[0])[1:-1], True, self._s(meta))

    def const_def(self, meta: Any, c: list) -> ast.Const:
        return ast.Const(self._i(c[0]), c[1], self._s(meta))

    # ---------------------------------------------------------------- hands
    def hand_def(self, meta: Any, c: list) -> ast.HandAst:
        fingers = tuple(x for x in c[1:] if isinstance(x, ast.FingerAst))
        sensor_decls = [x for x in c[1:] if isinstance(x, tuple)]
        sensors = tuple(s for decl in sensor_decls for s in decl) if sensor_decls else None
        return ast.HandAst(self._i(c[0]), fingers, sensors, self._s(meta))

    def sensors_decl(self, meta: Any, c: list) -> tuple[ast.Ident, ...]:
        return tuple(self._i(t) for t in c)

    def finger_def(self, meta: Any, c: list) -> ast.FingerAst:
        return ast.FingerAst(self._i(c[0]), tuple(c[1:]), self._s(meta))

    def base(self, meta: Any, c: list) -> ast.Base:
        return ast.Base(c[0], c[1], self._s(meta))

    def link(self, meta: Any, c: list) -> ast.Link:
        return ast.Link(c[0], self._s(meta))

    def turn(self, meta: Any, c: list) -> ast.Turn:
        span = self._s(meta)
        return ast.Turn(ast.Rotation(c[0], c[1], span), span)

    def rotation(self, meta: Any, c: list) -> ast.Rotation:
        return ast.Rotation(c[0], c[1], self._s(meta))

    def tip(self, meta: Any, c: list) -> ast.Tip:
        return ast.Tip(c[0], self._s(meta))

    def joint_def(self, meta: Any, c: list) -> ast.JointAst:
        return ast.JointAst(self._i(c[0]), tuple(c[1:]), self._s(meta))

    def urdf_hand_def(self, meta: Any, c: list) -> ast.UrdfHandAst:
        path, items = c[1], c[2:]
        fingers = tuple(x for x in items if isinstance(x, ast.UrdfFingerAst))
        sensor_decls = [x for x in items if isinstance(x, tuple)]
        sensors = tuple(s for decl in sensor_decls for s in decl) if sensor_decls else None
        return ast.UrdfHandAst(
            self._i(c[0]),
            str(path)[1:-1],
            _span(self.file, path),
            fingers,
            sensors,
            self._s(meta),
            roots=tuple(x for x in items if isinstance(x, ast.UrdfRootAst)),
            joints=tuple(x for x in items if isinstance(x, ast.JointAst)),
        )

    def urdf_root(self, meta: Any, c: list) -> ast.UrdfRootAst:
        if len(c) == 1:  # `root rotation R`
            return ast.UrdfRootAst(None, c[0], self._s(meta))
        return ast.UrdfRootAst(c[0], c[1], self._s(meta))

    def urdf_finger(self, meta: Any, c: list) -> ast.UrdfFingerAst:
        frame, items = c[1], c[2:]
        return ast.UrdfFingerAst(
            self._i(c[0]),
            str(frame)[1:-1],
            _span(self.file, frame),
            tuple(x for x in items if isinstance(x, ast.Prop)),
            tuple(x for x in items if isinstance(x, ast.Rotation)),
            self._s(meta),
        )

    def tip_radius(self, meta: Any, c: list) -> ast.Prop:
        return self._tip_prop("radius", meta, c)

    def tip_offset(self, meta: Any, c: list) -> ast.Prop:
        return self._tip_prop("offset", meta, c)

    def _tip_prop(self, key: str, meta: Any, c: list) -> ast.Prop:
        """``radius R`` / ``offset V`` of a URDF finger, as a :class:`~dexlang.syntax.ast.Prop`
        whose key spans the keyword (the first word of the clause)."""
        span = self._s(meta)
        key_span = SourceSpan(span.file, span.line, span.column, span.line, span.column + len(key))
        return ast.Prop(ast.Ident(key, key_span), c[0], span)

    # ---------------------------------------------------------------- objects, environment
    def object_def(self, meta: Any, c: list) -> ast.ObjectAst:
        shapes = tuple(x for x in c[1:] if isinstance(x, ast.Ident))
        props = tuple(x for x in c[1:] if isinstance(x, ast.Prop))
        rotations = tuple(x for x in c[1:] if isinstance(x, ast.Rotation))
        return ast.ObjectAst(self._i(c[0]), shapes, props, rotations, self._s(meta))

    def _keyword(self, meta: Any, c: list) -> ast.Ident:
        return self._i(c[-1])

    shape = part_kind = prop_key = model_key = model_name = move_kind = frame = _keyword
    profile = stiff_key = _keyword

    def env_def(self, meta: Any, c: list) -> ast.EnvAst:
        return ast.EnvAst(tuple(c), self._s(meta))

    def env_part(self, meta: Any, c: list) -> ast.EnvPartAst:
        props = tuple(x for x in c[2:] if isinstance(x, ast.Prop))
        errors = [x for x in c[2:] if isinstance(x, ast.HoleErrorAst)]
        return ast.EnvPartAst(c[0], self._i(c[1]), props, self._s(meta), tuple(errors))

    def hole_error(self, meta: Any, c: list) -> ast.HoleErrorAst:
        return ast.HoleErrorAst(tuple(c), self._s(meta))

    def prop(self, meta: Any, c: list) -> ast.Prop:
        return ast.Prop(c[0], c[1], self._s(meta))

    # ---------------------------------------------------------------- grasps
    def grasp_def(self, meta: Any, c: list) -> ast.GraspAst:
        return ast.GraspAst(self._i(c[0]), tuple(c[1:]), self._s(meta))

    def contact(self, meta: Any, c: list) -> ast.ContactAst:
        return ast.ContactAst(self._i(c[0]), c[1], tuple(c[2:]), self._s(meta))

    def surface(self, meta: Any, c: list) -> ast.SurfaceAst:
        return ast.SurfaceAst(self._i(c[0]), c[1], c[2], self._s(meta))

    # ---------------------------------------------------------------- tasks
    def task_def(self, meta: Any, c: list) -> ast.TaskAst:
        params = tuple(p for p in c[1:-1] if p is not None)
        return ast.TaskAst(self._i(c[0]), params, c[-1], self._s(meta))

    def param(self, meta: Any, c: list) -> ast.Param:
        return ast.Param(self._i(c[0]), _unit(c[1]), self._s(meta))

    def block(self, meta: Any, c: list) -> tuple:
        return tuple(x for x in c if not isinstance(x, Token))

    statements = block

    def grasp_stmt(self, meta: Any, c: list) -> ast.GraspStmt:
        return ast.GraspStmt(self._i(c[0]), self._s(meta))

    def grasp_choice(self, meta: Any, c: list) -> ast.GraspStmt:
        options = tuple(self._i(tok) for tok in c)
        return ast.GraspStmt(options[0], self._s(meta), options)

    def call_stmt(self, meta: Any, c: list) -> ast.CallStmt:
        return ast.CallStmt(self._i(c[0]), tuple(x for x in c[1:] if x is not None), self._s(meta))

    def repeat_stmt(self, meta: Any, c: list) -> ast.RepeatStmt:
        return ast.RepeatStmt(c[0], c[1], self._s(meta))

    def run_stmt(self, meta: Any, c: list) -> ast.RunAst:
        return ast.RunAst(self._i(c[0]), tuple(x for x in c[1:] if x is not None), self._s(meta))

    def move(self, meta: Any, c: list) -> ast.MoveAst:
        extra = c[3] if len(c) > 3 else None
        sensor = extra if isinstance(extra, ast.SensorSpecAst) else None
        stiffness = extra if isinstance(extra, ast.StiffnessSpecAst) else None
        return ast.MoveAst(c[0], c[1], c[2], sensor, stiffness, self._s(meta))

    # ---------------------------------------------------------------- motion
    def motion(self, meta: Any, c: list) -> ast.MotionAst:
        return c[0]

    def _motion(self, meta: Any, kind: str, c: list, **fields: Any) -> ast.MotionAst:
        frame = next((x for x in c if isinstance(x, ast.Ident)), None)
        law = next(x for x in c if isinstance(x, ast.TimeLawAst))
        through = next((x[1] for x in c if isinstance(x, tuple) and x[0] == "through"), None)
        values = dict(vector=None, angle=None, axis=None, distance=None)
        values.update(fields)
        return ast.MotionAst(kind, through=through, frame=frame, time_law=law, span=self._s(meta), **values)

    def translate(self, meta: Any, c: list) -> ast.MotionAst:
        return self._motion(meta, "translate", c, vector=c[0])

    def rotate(self, meta: Any, c: list) -> ast.MotionAst:
        return self._motion(meta, "rotate", c, angle=c[0], axis=c[1])

    def screw(self, meta: Any, c: list) -> ast.MotionAst:
        rest = [x for x in c[1:] if not isinstance(x, (tuple, ast.Ident, ast.TimeLawAst))]
        return self._motion(meta, "screw", c, axis=c[0], angle=rest[0], distance=rest[1])

    def through(self, meta: Any, c: list) -> tuple[str, Any]:
        return ("through", c[0])

    def time_law(self, meta: Any, c: list) -> ast.TimeLawAst:
        kind, values = c[0]
        profile = c[1]
        steps = c[2][1] if c[2] is not None else ()
        return ast.TimeLawAst(
            values[0] if kind == "over" else None,
            values if kind == "speed" else (),
            profile,
            steps,
            self._s(meta),
        )

    def over(self, meta: Any, c: list) -> tuple:
        return ("over", (c[0],))

    def speed(self, meta: Any, c: list) -> tuple:
        return ("speed", tuple(x for x in c if x is not None))

    def step(self, meta: Any, c: list) -> tuple:
        return ("step", tuple(x for x in c if x is not None))

    # ---------------------------------------------------------------- forces
    def force_spec(self, meta: Any, c: list) -> ast.ForceSpecAst:
        return ast.ForceSpecAst(tuple(c), self._s(meta))

    def weight(self, meta: Any, c: list) -> ast.ForceTerm:
        return ast.ForceTerm("weight", (), None, (), self._s(meta))

    def no_force(self, meta: Any, c: list) -> ast.ForceTerm:
        return ast.ForceTerm("none", (), None, (), self._s(meta))

    def force_box(self, meta: Any, c: list) -> ast.ForceTerm:
        return ast.ForceTerm("box", tuple(e for e in c if isinstance(e, ast.Entry)), None, (), self._s(meta))

    def spectrum(self, meta: Any, c: list) -> ast.ForceTerm:
        return ast.ForceTerm("spectrum", tuple(c[1:]), self._i(c[0]), (), self._s(meta))

    def wrench(self, meta: Any, c: list) -> ast.ForceTerm:
        return ast.ForceTerm("wrench", (), None, tuple(x for x in c if x is not None), self._s(meta))

    def entry(self, meta: Any, c: list) -> ast.Entry:
        return ast.Entry(self._i(c[0]), c[1], self._s(meta))

    # ---------------------------------------------------------------- sensors
    def sensor_spec(self, meta: Any, c: list) -> ast.SensorSpecAst:
        accept = next((x for x in c[1:] if isinstance(x, ast.Ident)), None)
        timeout = next((x for x in c[1:] if not isinstance(x, ast.Ident)), None)
        return ast.SensorSpecAst(c[0], timeout, self._s(meta), accept)

    def on_miss(self, meta: Any, c: list) -> ast.Ident:
        return ast.Ident("continue", self._s(meta))

    def timeout(self, meta: Any, c: list) -> Any:
        return c[0]

    def or_cond(self, meta: Any, c: list) -> ast.CondAst:
        return ast.CondAst("or", tuple(c), self._s(meta))

    def and_cond(self, meta: Any, c: list) -> ast.CondAst:
        return ast.CondAst("and", tuple(c), self._s(meta))

    def comparison(self, meta: Any, c: list) -> ast.CompareAst:
        return ast.CompareAst(c[0], str(c[1]), c[2], self._s(meta))

    def object_sensor(self, meta: Any, c: list) -> ast.SensorAst:
        return ast.SensorAst("object", None, None, self._i(c[0]), self._s(meta))

    def finger_sensor(self, meta: Any, c: list) -> ast.SensorAst:
        return ast.SensorAst("finger", self._i(c[0]), None, self._i(c[1]), self._s(meta))

    def joint_sensor(self, meta: Any, c: list) -> ast.SensorAst:
        return ast.SensorAst("joint", self._i(c[0]), c[1], self._i(c[2]), self._s(meta))

    # ---------------------------------------------------------------- stiffness
    def stiffness_spec(self, meta: Any, c: list) -> ast.StiffnessSpecAst:
        items = tuple(x for x in c if isinstance(x, ast.StiffItem))
        into = next((x for x in c if isinstance(x, ast.IntoAst)), None)
        return ast.StiffnessSpecAst(items, into, self._s(meta))

    def stiff_item(self, meta: Any, c: list) -> ast.StiffItem:
        return ast.StiffItem(c[0], tuple(x for x in c[1:] if x is not None), self._s(meta))

    def into(self, meta: Any, c: list) -> ast.IntoAst:
        return ast.IntoAst(self._i(c[0]), tuple(c[1:]), self._s(meta))

    # ---------------------------------------------------------------- expressions
    def number(self, meta: Any, c: list) -> ast.Number:
        text = str(c[0])
        is_int = text.isdigit()
        return ast.Number(float(text), _unit(c[1]), self._s(meta), is_int)

    def name(self, meta: Any, c: list) -> ast.Name:
        return ast.Name(str(c[0]), self._s(meta))

    def call(self, meta: Any, c: list) -> ast.Call:
        return ast.Call(self._i(c[0]), tuple(x for x in c[1:] if x is not None), self._s(meta))

    def paren(self, meta: Any, c: list) -> ast.Expr:
        if c[1] is None:
            return c[0]
        return ast.Paren(c[0], _unit(c[1]), self._s(meta))

    def vector(self, meta: Any, c: list) -> ast.VectorLit:
        return ast.VectorLit(tuple(c[:-1]), _unit(c[-1]), self._s(meta))

    def list_lit(self, meta: Any, c: list) -> ast.ListLit:
        items = tuple(x for x in c[:-1] if x is not None)
        return ast.ListLit(items, _unit(c[-1]), self._s(meta))


_BUILDER = _Builder()


class _TooDeep(Exception):
    """Raised by the lexer at the bracket that nests deeper than MAX_NESTING."""

    def __init__(self, token: Token) -> None:
        super().__init__(str(token))
        self.token = token


class _Depth:
    """The bracket depth of the text being lexed (one parse at a time: ``_LOCK``)."""

    def __init__(self) -> None:
        self.depth = 0

    def open(self, token: Token) -> Token:
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise _TooDeep(token)
        return token

    def close(self, token: Token) -> Token:
        self.depth = max(0, self.depth - 1)
        return token


_DEPTH = _Depth()


def _lark(**options: Any) -> Lark:
    grammar = (grammar_dir() / "dexlang.lark").read_text(encoding="utf-8")
    return Lark(
        grammar,
        parser="lalr",
        lexer="contextual",
        propagate_positions=True,
        maybe_placeholders=True,
        start=["start", "statements", "expr"],
        cache=True,
        **options,
    )


@cache
def _parser() -> Lark:
    """The parser of :func:`parse`: its lexer counts brackets (``_DEPTH``, under ``_LOCK``)."""
    brackets = {name: _DEPTH.open for name in ("LPAR", "LSQB", "LBRACE")}
    brackets.update({name: _DEPTH.close for name in ("RPAR", "RSQB", "RBRACE")})
    return _lark(lexer_callbacks=brackets)


@cache
def grammar_parser() -> Lark:
    """The Lark parser of the grammar, for tools that need its terminals or an interactive parse
    (what the grammar accepts at a cursor: :mod:`dexlang.completion`); start symbols
    ``start``, ``statements`` and ``expr``.  A parser of its own: it does not count brackets, so
    tools may lex and parse pieces of text at any time, from any thread."""
    return _lark()


def parse(text: str, filename: str = "<input>") -> ast.Module:
    """Parse one source file into an :class:`~dexlang.syntax.ast.Module`.

    Raises :class:`~dexlang.errors.SourceErrors` on syntax errors: the first one, and one per
    later top-level item that has its own (found by parsing again from the next line that
    starts a top-level item at column 1 outside any bracket).
    """
    try:
        items = _run("start", text, filename)
    except SourceErrors as first:
        raise SourceErrors(first.errors + _later_errors(text, filename, first.errors[0])) from None
    return ast.Module(filename, text, items)


_TOP_LEVEL = re.compile(r"(use|const|hand|object|environment|grasp|task|run)\b")


def _item_starts(text: str) -> list[int]:
    """0-based indices of lines that start a top-level item outside every bracket."""
    starts, depth = [], 0
    for index, line in enumerate(split_lines(text)):
        if depth == 0 and _TOP_LEVEL.match(line):
            starts.append(index)
        depth = max(0, depth + bracket_balance(line))
    return starts


def _later_errors(text: str, filename: str, first: SourceError) -> list[SourceError]:
    """Syntax errors after ``first``, each in a later top-level item."""
    found: list[SourceError] = []
    lines = text.split("\n")
    last_line = first.span.line if first.span else len(lines)
    for start in _item_starts(text):
        if start + 1 <= last_line:
            continue
        rest = "\n" * start + "\n".join(lines[start:])
        try:
            _run("start", rest, filename)
        except SourceErrors as exc:
            err = exc.errors[0]
            err.source_line = _source_line(text, err.span.line) if err.span else None
            found.append(err)
            last_line = err.span.line if err.span else len(lines)
            continue
        break
    return found


def parse_statements(text: str, filename: str = "<repl>") -> tuple[ast.Stmt, ...]:
    """Parse task-body statements on their own (moves, calls, ``grasp``, ``repeat``)."""
    return _run("statements", text, filename)


def parse_expression(text: str, filename: str = "<expr>") -> ast.Expr:
    """Parse a single expression, e.g. a task argument typed in the REPL."""
    return _run("expr", text, filename)


def _run(start: str, text: str, filename: str) -> Any:
    if len(text) > MAX_SOURCE_SIZE:
        raise SourceErrors([too_large(filename, f"{len(text):,} characters")])
    parser = _parser()
    with _LOCK:
        _BUILDER.file = SourceName(filename, text)
        _DEPTH.depth = 0
        try:
            tree = parser.parse(text, start=start)
        except UnexpectedInput as exc:
            raise SourceErrors([_syntax_error(parser, exc, text, filename)]) from None
        except _TooDeep as exc:
            raise SourceErrors([_too_deep(exc.token, text, filename)]) from None
        return _BUILDER.transform(tree)


def too_large(filename: str, size: str) -> SourceError:
    """The error for a source of ``size`` (in words) beyond MAX_SOURCE_SIZE (no line shown)."""
    return SourceError(
        f"this source is too large ({size}; at most {MAX_SOURCE_SIZE:,} are read)",
        SourceSpan(filename, 1, 1),
        hint="split it into modules joined with 'use \"file.dex\"'",
    )


def _too_deep(token: Token, text: str, filename: str) -> SourceError:
    line, column = token.line or 1, token.column or 1  # lexed tokens always have them
    return SourceError(
        f"brackets and blocks nest more than {MAX_NESTING} deep here",
        SourceSpan(filename, line, column, line, column + 1),
        hint="name inner values with 'const', or move inner blocks into tasks of their own",
        source_line=_source_line(text, line),
    )


def _source_line(text: str, line: int) -> str:
    return line_text(text, line) or ""


def _expected_words(parser: Lark, names: set[str]) -> str:
    words = sorted({describe_terminal(parser, n) for n in names})
    if len(words) > 8:
        words = words[:8] + ["..."]
    if len(words) == 1:
        return words[0]
    return ", ".join(words[:-1]) + " or " + words[-1]


def _syntax_error(parser: Lark, exc: UnexpectedInput, text: str, filename: str) -> SourceError:
    if isinstance(exc, UnexpectedEOF) or (isinstance(exc, UnexpectedToken) and exc.token.type == "$END"):
        return _eof_error(parser, exc, text, filename)
    if isinstance(exc, UnexpectedToken):
        return _token_error(parser, exc, text, filename)
    assert isinstance(exc, UnexpectedCharacters)
    return _char_error(parser, exc, text, filename)


def _eof_error(parser: Lark, exc: UnexpectedInput, text: str, filename: str) -> SourceError:
    # the caret goes where the text stops: after the last code, not after trailing comments
    lines = split_lines(text)
    line = len(lines)
    while line > 1 and not without_comment(lines[line - 1]).strip():
        line -= 1
    column = len(without_comment(lines[line - 1]).rstrip()) + 1
    expected = getattr(exc, "expected", None) or set()
    message = "unexpected end of file"
    if expected:
        message += f"; expected {_expected_words(parser, set(expected))}"
    opened = unclosed_bracket(text)
    hint = None
    if opened is not None:
        bracket, at_line, at_col = opened
        hint = f"the '{bracket}' opened at line {at_line}, column {at_col} is never closed"
    span = SourceSpan(filename, line, column, line, column + 1)
    return SourceError(message, span, hint=hint, source_line=lines[line - 1])


def _token_error(parser: Lark, exc: UnexpectedToken, text: str, filename: str) -> SourceError:
    tok = exc.token
    value = str(tok)
    expected = set(exc.expected) if exc.expected else set()
    message = f"unexpected {describe_token(tok)}"
    if expected:
        message += f"; expected {_expected_words(parser, expected)}"
    span = SourceSpan(filename, tok.line, tok.column, tok.end_line, tok.end_column)
    return SourceError(
        message,
        span,
        hint=_token_hint(value, tok.type, expected, text, tok.line, tok.column),
        source_line=_source_line(text, tok.line),
    )


def describe_token(tok: Token) -> str:
    """How a token is named in a message: ``'foo'`` or ``end of file``."""
    if tok.type == "$END":
        return "end of file"
    return f"'{tok}'"


_MOVES = ("FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE")
_TOP_WORDS = ("use", "const", "hand", "object", "environment", "grasp", "task", "run")


def _word_before(text: str, line: int, column: int) -> str:
    """The text on ``line`` just before ``column`` (for hints)."""
    return _source_line(text, line)[: column - 1].rstrip()


def _token_hint(value: str, kind: str, expected: set[str], text: str, line: int, column: int) -> str | None:
    """A likely fix for an unexpected token ``value`` of terminal ``kind`` at ``line:column``."""
    before = _word_before(text, line, column)
    previous = before.split()[-1] if before.split() else ""
    for word in (value, previous):
        if word.upper() in _MOVES and word != word.upper():
            return f"move keywords are written in capitals: {word.upper()}"
    if kind == "NAME" and value.isalpha() and ("UNIT" in expected or before[-1:].isdigit()):
        return f"'{value}' is not a unit; units are: {' '.join(UNIT_NAMES)}"
    if before.strip() in _TOP_WORDS and before == before.strip() and line > 1:
        return f"'{before}' was read as a name continuing the line above; is that line incomplete?"
    if value in ("at", "rotation") and "ROOT" in expected:
        return "place a URDF hand's root link with 'root at (x, y, z) mm rotation ANGLE about AXIS'"
    if "OVER" in expected and "AT" in expected:
        return "a motion needs a duration ('over 2 s') or a speed ('at 10 mm/s')"
    if kind in ("STAR", "SLASH") and "UNIT" in expected:
        return "write compound units without spaces, e.g. N*mm or mm/s"
    if value == "=" and "EQUAL" not in expected:
        return "properties are written without '=', e.g. 'mass 50 g'"
    if kind in {"RBRACE", "RPAR", "RSQB"}:
        return "this closing bracket has no matching opening bracket, or something is missing before it"
    if "SEMICOLON" not in expected and value == ";" and column > 1:
        return "';' may only end a statement"
    return None


def _char_error(parser: Lark, exc: UnexpectedCharacters, text: str, filename: str) -> SourceError:
    source = _source_line(text, exc.line)
    char = source[exc.column - 1] if 0 < exc.column <= len(source) else ""
    allowed = set(exc.allowed or ())
    visible = printable(char) == char
    message = f"unexpected character '{char}'" if visible else f"unexpected character U+{ord(char):04X}"
    if allowed:
        message += f"; expected {_expected_words(parser, allowed)}"
    hints = {
        "°": "write degrees as 'deg', e.g. 30 deg",
        "'": "strings are written in double quotes",
        '"': "this string is not closed on its line",
        "µ": "write micrometres as 'um'",
    }
    hint = hints.get(char)
    if hint is None and not visible:
        hint = (
            f"an invisible character (drawn as {printable(char)} above) is not allowed here; "
            "words are separated by spaces, tabs and line feeds only"
        )
    if hint is None and "UNIT" in allowed and char.isalpha():
        word = _word_at(source, exc.column)
        hint = f"'{word}' is not a unit; units are: {' '.join(UNIT_NAMES)}"
    span = SourceSpan(filename, exc.line, exc.column, exc.line, exc.column + 1)
    return SourceError(message, span, hint=hint, source_line=source)


def _word_at(line: str, column: int) -> str:
    end = column - 1
    while end < len(line) and (line[end].isalnum() or line[end] == "_"):
        end += 1
    return line[column - 1 : end]
