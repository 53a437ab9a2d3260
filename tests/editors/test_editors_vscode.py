"""The VS Code extension (editors/vscode): its TextMate grammar's scopes on the shipped
programs, tokenized by vscode-textmate + vscode-oniguruma under node as VS Code does, checked
token by token against the real Lark lexer; its word lists against the Lark grammar; its
manifest; and the server started the way the extension starts it.

The tokenizer tests need node and ``npm ci`` in editors/vscode (``.ci/run`` does it and sets
``DEXLANG_REQUIRE_NODE=1``: there a missing node or package fails instead of skipping).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from dexlang.completion import keywords
from dexlang.lsp.index import ProgramIndex
from dexlang.lsp.positions import code_units
from dexlang.semantics.evaluate import FUNCTIONS
from dexlang.dimensions import UNITS
from dexlang.syntax import parse
from dexlang.syntax.lexicon import UNIT_NAMES
from dexlang.syntax.parser import grammar_parser

ROOT = Path(__file__).resolve().parents[2]
EXTENSION = ROOT / "editors" / "vscode"
GRAMMAR = EXTENSION / "syntaxes" / "dexlang.tmLanguage.json"
FILES = sorted((ROOT / "programs").rglob("*.dex")) + sorted((ROOT / "stdlib").rglob("*.dex"))
MOVES = ("FREE_MOVE", "GUARDED_MOVE", "COMPLIANT_MOVE")


def _node() -> str:
    node = shutil.which("node")
    if node is None or not (EXTENSION / "node_modules" / "vscode-textmate").is_dir():
        reason = "node and `npm ci` in editors/vscode are needed for the TextMate tokenizer"
        if os.environ.get("DEXLANG_REQUIRE_NODE") == "1":
            pytest.fail(reason)
        pytest.skip(reason)
    return node


@pytest.fixture(scope="module")
def tokenized() -> dict[str, list[list[list[Any]]]]:
    """The TextMate tokens of every shipped program and stdlib module, by file."""
    run = subprocess.run(
        [_node(), str(Path(__file__).with_name("tokenize.js")), str(EXTENSION), *map(str, FILES)],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def scopes_at(tokens: list[list[list[Any]]], text: str, line: int, column: int) -> list[str]:
    """The scopes at dexlang's 1-based (line, column) (a code-point column)."""
    source = text.split("\n")[line - 1]
    unit = code_units(source[: column - 1], "utf-16")
    for start, end, scopes in tokens[line - 1]:
        if start <= unit < end:
            return scopes
    raise AssertionError(f"no token at {line}:{column}")


def lark_tokens(text: str) -> list[Any]:
    """The tokens the real parser reads (its contextual lexer), comments left out."""
    return list(grammar_parser().parse_interactive(text, start="start").iter_parse())


def _kinds() -> dict[str, str]:
    return {t.name: t.pattern.value for t in grammar_parser().terminals if t.pattern.type == "str"}


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_token_the_parser_reads_has_its_scope(tokenized: dict, path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    tokens = tokenized[str(path)]
    words = set(keywords())
    kinds = _kinds()
    checked = 0
    previous = None
    for tok in lark_tokens(text):
        scopes = set(scopes_at(tokens, text, tok.line, tok.column))
        value = str(tok)
        if tok.type == "NUMBER":
            assert "constant.numeric.dexlang" in scopes, (tok, scopes)
        elif tok.type == "UNIT":
            assert "keyword.other.unit.dexlang" in scopes, (tok, scopes)
        elif tok.type == "STRING":
            assert "string.quoted.double.dexlang" in scopes, (tok, scopes)
        elif tok.type == "CMP":
            assert "keyword.operator.comparison.dexlang" in scopes, (tok, scopes)
        elif value in MOVES:
            assert "keyword.control.move.dexlang" in scopes, (tok, scopes)
        elif previous is not None and str(previous) == "model" and tok.type == "NAME":  # a contact model
            assert "constant.language.model.dexlang" in scopes, (tok, scopes)
        elif tok.type in kinds and value in words:
            assert any(s.startswith(("keyword.", "constant.language.model")) for s in scopes), (tok, scopes)
        elif tok.type == "NAME" and value not in words:  # a name used as a keyword cannot be told apart
            assert not any(s.startswith(("keyword.", "constant.")) for s in scopes), (tok, scopes)
        else:
            previous = tok
            continue
        previous = tok
        checked += 1
    assert checked > 20


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_comments_and_definition_names_have_their_scopes(tokenized: dict, path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    tokens = tokenized[str(path)]
    comments = [t for t in grammar_parser().lex(text, dont_ignore=True) if t.type == "COMMENT"]
    for comment in comments:
        for column in (comment.column, comment.end_column - 1):
            scopes = scopes_at(tokens, text, comment.line, column)
            assert any(s.startswith("comment.line.") for s in scopes), (comment, scopes)
    index = ProgramIndex([parse(text, str(path))])
    assert index.symbols
    for symbol in index.symbols:
        scopes = scopes_at(tokens, text, symbol.name_span.line, symbol.name_span.column)
        wanted = "variable.parameter." if symbol.kind == "parameter" else "entity.name."
        assert any(s.startswith(wanted) for s in scopes), (symbol.kind, symbol.name, scopes)


def _alternation(pattern: str) -> list[str]:
    match = re.fullmatch(r"\\b\(\?:([^()]*)\)\\b(?:\(\?=.*\))?", pattern)
    assert match is not None, pattern
    return match.group(1).split("|")


def test_the_grammars_words_are_the_lark_grammars() -> None:
    repository = json.loads(GRAMMAR.read_text(encoding="utf-8"))["repository"]
    groups = {name: _alternation(repository[name]["match"]) for name in ("moves", "declarations", "control", "keywords")}
    every = [w for group in groups.values() for w in group]
    assert len(every) == len(set(every)), "a word is in two groups"
    assert set(every) == set(keywords())
    assert groups["moves"] == list(MOVES)
    assert set(_alternation(repository["functions"]["match"])) == set(FUNCTIONS)
    # contact models are names from a registry, not keywords: any name after 'model'
    assert repository["models"]["match"].startswith("\\b(model)\\s+")


def test_the_grammars_units_are_the_lark_grammars() -> None:
    lark = (ROOT / "grammar" / "dexlang.lark").read_text(encoding="utf-8")
    lark_units = re.search(r"_UNIT_NAME: /\(([^)]*)\)", lark)
    assert lark_units is not None
    pattern = json.loads(GRAMMAR.read_text(encoding="utf-8"))["repository"]["numbers"]["match"]
    textmate_units = re.search(r"\(\?:((?:[A-Za-z]+\|)+[A-Za-z]+)\)\(\?!\[A-Za-z0-9_\]\)", pattern)
    assert textmate_units is not None
    assert set(textmate_units.group(1).split("|")) == set(lark_units.group(1).split("|")) == set(UNIT_NAMES)
    assert set(UNIT_NAMES) == set(UNITS)


def test_the_manifest_declares_the_language_and_starts_dex_lsp() -> None:
    manifest = json.loads((EXTENSION / "package.json").read_text(encoding="utf-8"))
    (language,) = manifest["contributes"]["languages"]
    assert language["id"] == "dexlang" and language["extensions"] == [".dex"]
    (grammar,) = manifest["contributes"]["grammars"]
    assert grammar["language"] == "dexlang"
    assert json.loads((EXTENSION / grammar["path"]).read_text())["scopeName"] == grammar["scopeName"]
    settings = manifest["contributes"]["configuration"]["properties"]
    assert [settings["dexlang.server.command"]["default"], *settings["dexlang.server.args"]["default"]] == [
        "dex",
        "lsp",
    ]
    assert "vscode-languageclient" in manifest["dependencies"]
    entry = (EXTENSION / manifest["main"]).read_text(encoding="utf-8")
    assert 'require("vscode-languageclient/node")' in entry
    assert 'config.get("server.command", "dex")' in entry and 'config.get("server.args", ["lsp"])' in entry
    configuration = json.loads((EXTENSION / language["configuration"]).read_text(encoding="utf-8"))
    assert configuration["comments"] == {"lineComment": "//"}
    assert configuration["brackets"] == [["{", "}"], ["[", "]"], ["(", ")"]]
    assert {p["open"] for p in configuration["autoClosingPairs"]} == {"{", "[", "(", '"'}


@pytest.mark.slow
def test_the_server_starts_as_the_extension_starts_it() -> None:
    """``dex lsp --stdio`` (vscode-languageclient adds ``--stdio`` for the stdio transport)."""
    dex = Path(sys.executable).with_name("dex")
    assert dex.is_file(), "the dex script of this environment"
    body = json.dumps({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"capabilities": {}}})
    exit_ = json.dumps({"jsonrpc": "2.0", "method": "exit"})
    frames = "".join(f"Content-Length: {len(m)}\r\n\r\n{m}" for m in (body, exit_))
    run = subprocess.run([str(dex), "lsp", "--stdio"], input=frames.encode(), capture_output=True, timeout=60, check=False)
    reply = run.stdout.decode()
    assert '"name": "dexlang"' in reply or '"name":"dexlang"' in reply, (reply, run.stderr.decode())
    assert '"hoverProvider": true' in reply or '"hoverProvider":true' in reply
