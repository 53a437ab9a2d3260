"""Robustness: random and mutated programs raise nothing but DexError (never a traceback)."""

from __future__ import annotations

import contextlib
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dexlang.compiled.ir import Program
from dexlang.compiler import compile_checked, compile_source
from dexlang.errors import DexError
from dexlang.semantics.session import CheckedRun

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = sorted((ROOT / "programs").glob("*.dex"))
TEXTS = [p.read_text(encoding="utf-8") for p in PROGRAMS]
_TOKEN = re.compile(r'"[^"\n]*"|[A-Za-z_][A-Za-z0-9_]*|\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|\S')

VOCABULARY = sorted(
    {t for text in TEXTS for t in _TOKEN.findall(text)}
    | {
        "0",
        "-1",
        "1e309",
        "1e-30",
        "0.0",
        "°",
        "'",
        "=",
        "%",
        "\n",
        "{",
        "}",
        "(",
        ")",
        "[",
        "]",
        "inch",
        "free_move",
        "run",
        "main",
        "use",
        "hands.nothing",
        '"missing.dex"',
        "1e6",
        "ms",
    }
)

SETTINGS = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)


def compiled(run: CheckedRun) -> Program:
    """The program of a run the session checked."""
    return compile_checked(run.program, run.sources)


def attempt(text: str) -> None:
    """Compile ``text``: a DexError is an accepted outcome, any other exception fails the test."""
    with contextlib.suppress(DexError):
        compile_source(text, "fuzz.dex", ROOT / "programs")


@SETTINGS
@given(st.lists(st.sampled_from(VOCABULARY), max_size=60))
def test_random_token_soup(tokens: list[str]) -> None:
    attempt(" ".join(tokens))


@st.composite
def mutated(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from(TEXTS))
    tokens = _TOKEN.findall(text)
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(tokens) - 1))
        op = draw(st.sampled_from(["delete", "replace", "insert", "duplicate", "swap"]))
        if op == "delete":
            del tokens[i]
        elif op == "replace":
            tokens[i] = draw(st.sampled_from(VOCABULARY))
        elif op == "insert":
            tokens.insert(i, draw(st.sampled_from(VOCABULARY)))
        elif op == "duplicate":
            tokens.insert(i, tokens[i])
        else:
            j = draw(st.integers(0, len(tokens) - 1))
            tokens[i], tokens[j] = tokens[j], tokens[i]
    return " ".join(tokens)


@pytest.mark.slow
@SETTINGS
@given(mutated())
def test_mutated_programs(text: str) -> None:
    attempt(text)


@pytest.mark.slow
@SETTINGS
@given(
    st.sampled_from(TEXTS),
    st.integers(0, 10_000),
    st.sampled_from(["0", "-5", "1e-9", "1e308", "1e309", "0 mm", "-1 s", "(0, 0, 0)", "[1, 0]", "x", "1 N"]),
)
def test_numbers_replaced(text: str, index: int, replacement: str) -> None:
    numbers = list(re.finditer(r"\d+(?:\.\d+)?", text))
    match = numbers[index % len(numbers)]
    attempt(text[: match.start()] + replacement + text[match.end() :])


@pytest.mark.slow
@SETTINGS
@given(st.lists(mutated(), min_size=1, max_size=3))
def test_session_feeds_and_compiles(texts: list[str]) -> None:
    from dexlang.semantics import Session

    session = Session(ROOT / "programs")
    for text in texts:
        with contextlib.suppress(DexError):  # only DexError is an accepted outcome
            session.feed(text)
            compiled(session.check_run())
