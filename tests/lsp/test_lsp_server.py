"""``dex lsp`` driven over stdio by a real JSON-RPC client, on the shipped programs.

Every test talks to the server process as an editor does (didOpen, didChange, requests) and
checks what it answers against the checker itself: a diagnostic carries the message and the
carets of ``dex check`` on the same file.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
from lsp_client import LspClient, default_capabilities, uri

ROOT = Path(__file__).resolve().parents[2]
PEG = "programs/peg_in_hole.dex"
ROLLING = "programs/rolling_sphere.dex"
MOVES = "programs/lib/moves.dex"


def dex_check(path: Path, cwd: Path) -> tuple[str, int, int, int, str | None]:
    """The first error of ``dex check``: (message, line, column, caret width, hint)."""
    run = subprocess.run(
        [sys.executable, "-m", "dexlang", "check", str(path.relative_to(cwd))],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 1, run.stderr
    lines = run.stderr.splitlines()
    head = re.match(r"^.*?:(\d+):(\d+): error: (.*)$", lines[0])
    assert head is not None, run.stderr
    width = lines[2].count("^")
    hint = lines[3].removeprefix("hint: ") if len(lines) > 3 and lines[3].startswith("hint: ") else None
    return head.group(3), int(head.group(1)), int(head.group(2)), width, hint


def line_of(text: str, needle: str, after: str = "") -> tuple[int, int]:
    """The 0-based line and column of the first ``needle`` on a line containing ``after``."""
    for number, line in enumerate(text.split("\n")):
        if needle in line and after in line:
            return number, line.index(needle)
    raise AssertionError(f"{needle!r} not found")


def position(diagnostic: dict) -> tuple[int, int, int, int]:
    r = diagnostic["range"]
    return r["start"]["line"], r["start"]["character"], r["end"]["line"], r["end"]["character"]


@pytest.mark.slow
def test_a_diagnostic_has_the_message_and_the_carets_of_dex_check(client: LspClient, workspace: Path) -> None:
    good = (workspace / PEG).read_text()
    bad = good.replace("contact f3 on side(330", "contact f4 on side(330")
    path = workspace / "programs/bad_finger.dex"
    path.write_text(bad)
    message, line, column, width, hint = dex_check(path, workspace)
    assert message == "hand 'karlsruhe' has no finger 'f4'"

    document = client.open(path, bad)
    (diagnostic,) = client.diagnostics(document, 1)
    assert diagnostic["message"] == message
    assert position(diagnostic) == (line - 1, column - 1, line - 1, column - 1 + width)
    assert diagnostic["severity"] == 1 and diagnostic["source"] == "dex"
    (related,) = diagnostic["relatedInformation"]
    assert related["message"] == f"hint: {hint}"
    assert related["location"] == {"uri": document, "range": diagnostic["range"]}

    client.change(document, good, 2)  # the fix, not saved
    assert client.diagnostics(document, 2) == []


@pytest.mark.slow
def test_columns_after_characters_beyond_the_bmp_are_utf16_units(client: LspClient, workspace: Path) -> None:
    text = 'hand h from urdf "hand\U0001f600\U0001f916.urdf" { finger ff tip_frame "tip" radius 8 zz }\n'
    path = workspace / "programs/emoji.dex"
    path.write_text(text)
    message, line, column, width, _hint = dex_check(path, workspace)
    assert (line, text.index("zz")) == (1, column - 1)  # dex check counts code points
    (diagnostic,) = client.diagnostics(client.open(path, text), 1)
    assert diagnostic["message"] == message
    assert position(diagnostic) == (0, column - 1 + 2, 0, column - 1 + 2 + width)  # two surrogate pairs


@pytest.mark.slow
def test_hover_shows_a_constant_with_its_value_and_where_it_is_defined(
    client: LspClient, workspace: Path
) -> None:
    text = (workspace / PEG).read_text()
    document = client.open(workspace / PEG, text)
    client.diagnostics(document, 1)
    line, column = line_of(text, "peg_radius", after="cylinder")
    hover = client.at("textDocument/hover", document, line, column + 3)
    value = hover["contents"]["value"]
    assert hover["contents"]["kind"] == "markdown"
    assert "```dex\nconst peg_radius = 10 mm\n```" in value
    assert "**constant** `peg_radius` — defined at `programs/peg_in_hole.dex:24:7`" in value
    assert "`10 mm` (0.01 m in SI): a length (mm)" in value
    assert hover["range"] == {
        "start": {"line": line, "character": column},
        "end": {"line": line, "character": column + len("peg_radius")},
    }


def test_hover_shows_a_contact_and_a_unit(client: LspClient, workspace: Path) -> None:
    text = (workspace / PEG).read_text()
    document = client.open(workspace / PEG, text)
    line, column = line_of(text, "f2", after="contact")
    value = client.at("textDocument/hover", document, line, column)["contents"]["value"]
    assert "contact of grasp `tripod` on `side(210 deg, 5 mm)` of the cylinder `peg`" in value
    assert (
        "model PF: point contact with friction (a force inside the friction cone), mu 0.4, fmax 10 N" in value
    )
    assert "finger of hand `karlsruhe`, tip radius 10 mm" in value
    line, column = line_of(text, "mN*mm", after="my [-33000")
    hover = client.at("textDocument/hover", document, line, column + 1)
    assert hover["contents"]["value"] == "**mN*mm**: a moment, 1 mN*mm = 1e-06 N·m"
    assert hover["range"]["start"] == {"line": line, "character": column}
    line, column = line_of(text, "PF", after="contact f1")
    hover = client.at("textDocument/hover", document, line, column)["contents"]["value"]
    assert (
        hover
        == "contact model `PF`: point contact with friction (a force inside the friction cone) (report sec. 4.1)"
    )
    line, column = line_of(text, "GUARDED_MOVE")
    assert (
        "sensor supervision" in client.at("textDocument/hover", document, line, column)["contents"]["value"]
    )
    line, column = line_of(text, "N*mm/rad", after="angular")
    hover = client.at("textDocument/hover", document, line, column)
    assert hover["contents"]["value"] == "**N*mm/rad**: an angular stiffness, 1 N*mm/rad = 0.001 N·m/rad"


def test_completion_offers_the_hands_fingers(client: LspClient, workspace: Path) -> None:
    text = (workspace / PEG).read_text()
    typed = text.replace("timeout 2 s", "or finger(", 1)
    document = client.open(workspace / PEG, typed)
    client.diagnostics(document, 1)
    line, column = line_of(typed, "finger(", after="or")
    result = client.at("textDocument/completion", document, line, column + len("finger("))
    items = result["items"]
    assert [i["label"] for i in items] == ["f1", "f2", "f3"]
    assert all(i["kind"] == 10 for i in items)  # Property
    edit = items[0]["textEdit"]["range"]
    assert edit["start"] == edit["end"] == {"line": line, "character": column + len("finger(")}
    line, column = line_of(typed, "mass 50 g")
    units = client.at("textDocument/completion", document, line, column + len("mass 50 "))["items"]
    assert [i["label"] for i in units] == ["g", "mg", "kg"]


def test_go_to_a_definition_in_an_imported_file(client: LspClient, workspace: Path) -> None:
    text = (workspace / ROLLING).read_text()
    document = client.open(workspace / ROLLING, text)
    line, column = line_of(text, "lift(")
    (location,) = client.at("textDocument/definition", document, line, column + 1)
    assert location["uri"] == uri(workspace / MOVES)
    moves = (workspace / MOVES).read_text()
    def_line, def_column = line_of(moves, "lift", after="task")
    assert location["range"]["start"] == {"line": def_line, "character": def_column}
    line, column = line_of(text, "karlsruhe", after="use")
    (location,) = client.at("textDocument/definition", document, line, column)
    assert location["uri"].endswith("/stdlib/hands/karlsruhe.dex")


def test_references_are_found_across_imports_and_the_workspace(client: LspClient, workspace: Path) -> None:
    moves = (workspace / MOVES).read_text()
    document = client.open(workspace / MOVES, moves)
    line, column = line_of(moves, "lift", after="task")
    found = client.at("textDocument/references", document, line, column, context={"includeDeclaration": True})
    places = {(Path(r["uri"].removeprefix("file://")).name, r["range"]["start"]["line"]) for r in found}
    rolling = (workspace / ROLLING).read_text()
    table = (workspace / "programs/table_approach.dex").read_text()
    assert places == {
        ("moves.dex", line),
        ("rolling_sphere.dex", line_of(rolling, "lift(")[0]),
        ("table_approach.dex", line_of(table, "lift(")[0]),
    }
    without = client.at(
        "textDocument/references", document, line, column, context={"includeDeclaration": False}
    )
    assert len(without) == 2


def test_document_symbols_list_definitions_and_moves(client: LspClient, workspace: Path) -> None:
    document = client.open(workspace / PEG)
    symbols = client.request("textDocument/documentSymbol", {"textDocument": {"uri": document}})
    outline = {s["name"]: [c["name"] for c in s.get("children") or []] for s in symbols}
    assert outline == {
        "err_x": [],
        "err_phi": [],
        "peg_radius": [],
        "peg_length": [],
        "peg": [],
        "environment": ["bench", "hole1"],
        "tripod": ["contact f1", "contact f2", "contact f3"],
        "approach": ["FREE_MOVE translate"],
        "touch": ["GUARDED_MOVE translate"],
        "insert": ["COMPLIANT_MOVE translate"],
        "insert_box": ["COMPLIANT_MOVE translate"],
        "main": [],
        "run main": [],
    }
    kinds = {s["name"]: s["kind"] for s in symbols}
    assert kinds["peg"] == 19 and kinds["tripod"] == 23 and kinds["touch"] == 12  # Object, Struct, Function
    hand = client.open(ROOT / "stdlib/hands/karlsruhe.dex")
    (karlsruhe,) = client.request("textDocument/documentSymbol", {"textDocument": {"uri": hand}})
    assert karlsruhe["name"] == "karlsruhe" and karlsruhe["kind"] == 5  # Class
    assert [(f["name"], [j["name"] for j in f["children"]]) for f in karlsruhe["children"]] == [
        (finger, ["th1", "th2", "th3"]) for finger in ("f1", "f2", "f3")
    ]


def test_a_placed_urdf_hand_hovers_and_outlines(client: LspClient, workspace: Path) -> None:
    program = workspace / "programs/urdf_upright_hand.dex"
    text = program.read_text()
    document = client.open(program, text)
    assert client.diagnostics(document, 1) == []
    line, column = line_of(text, "upright", after="from urdf")
    value = client.at("textDocument/hover", document, line, column)["contents"]["value"]
    assert "fingers index, middle, thumb, from `programs/hands/upright_hand.urdf`" in value
    assert "root link at (0, 0, -20) mm, turned 180 deg about (1, 0, 0) in the hand frame" in value
    assert "torque limits from the program for thumb_proximal" in value
    line, column = line_of(text, "index", after="tip_frame")
    value = client.at("textDocument/hover", document, line, column)["contents"]["value"]
    assert "finger of hand `upright`, tip radius 8 mm" in value
    assert (
        "fingertip frame at (0, 0, 40) mm, turned 90 deg about (0, -1, 0) in URDF link `index_distal_link`"
        in value
    )
    line, column = line_of(text, "thumb_proximal", after="joint")
    value = client.at("textDocument/hover", document, line, column)["contents"]["value"]
    assert "**joint** `thumb_proximal`" in value
    assert (
        "joint of finger `thumb` of URDF hand `upright`: torque limits [-0.2, 0.2] N·m, "
        "given here in place of the URDF's effort"
    ) in value
    (hand, *_) = client.request("textDocument/documentSymbol", {"textDocument": {"uri": document}})
    assert [(c["name"], c.get("detail")) for c in hand["children"]] == [
        ("index", None),
        ("middle", None),
        ("thumb", None),
        ("thumb_proximal", "torque"),
    ]


@pytest.mark.slow
def test_unsaved_imports_are_read_from_the_editor(client: LspClient, workspace: Path) -> None:
    moves = (workspace / MOVES).read_text()
    library = client.open(workspace / MOVES, moves.replace("task lift(", "task raise(", 1), version=1)
    client.diagnostics(library, 1)
    rolling = client.open(workspace / ROLLING)
    (diagnostic,) = client.diagnostics(rolling, 1)
    assert diagnostic["message"] == "unknown task 'lift'"
    assert position(diagnostic)[:2] == line_of((workspace / ROLLING).read_text(), "lift(")
    client.change(library, moves, 2)  # the library fixed in the editor: its importer is checked again
    client.diagnostics(library, 2)
    assert client.diagnostics(rolling, 1) == []


def test_an_error_in_an_imported_file_shows_on_its_use(client: LspClient, workspace: Path) -> None:
    moves = (workspace / MOVES).read_text()
    library = client.open(workspace / MOVES, moves.replace("over duration", "over duration duration", 1))
    (own,) = client.diagnostics(library, 1)
    text = (workspace / ROLLING).read_text()
    rolling = client.open(workspace / ROLLING, text)
    found = client.diagnostics(rolling, 1)
    line = own["range"]["start"]["line"] + 1
    column = own["range"]["start"]["character"] + 1
    prefixed = f"programs/lib/moves.dex:{line}:{column}: {own['message']}"
    # the library's tasks are lost with its syntax error: their calls are unknown, as dex check says
    assert [d["message"] for d in found] == [prefixed, "unknown task 'wiggle'", "unknown task 'lift'"]
    use_line, use_column = line_of(text, 'use "lib/moves.dex"')
    assert found[0]["range"]["start"] == {"line": use_line, "character": use_column}
    assert found[0]["relatedInformation"][0]["location"] == {"uri": library, "range": own["range"]}
    wiggle = found[1]["relatedInformation"]
    assert [r["message"] for r in wiggle] == [f"note: in roll_once(tilt) called at {ROLLING}:42:5"]


def test_a_library_changed_on_disk_is_read_again(client: LspClient, workspace: Path) -> None:
    library = workspace / "programs/lib/disk.dex"
    library.write_text(
        "task lower(h: mm) {\n  FREE_MOVE translate (0, 0, -h) in hand over 1 s force weight\n}\n"
    )
    text = (
        (workspace / PEG)
        .read_text()
        .replace("use hands.karlsruhe", 'use hands.karlsruhe\nuse "lib/disk.dex"', 1)
    )
    text = text.replace("  approach(10 mm)\n", "  approach(10 mm)\n  lower(2 mm)\n", 1)
    document = client.open(workspace / "programs/uses_disk.dex", text)
    assert client.diagnostics(document, 1) == []
    library.write_text(library.read_text().replace("lower(", "sink(", 1))  # saved by another program
    client.notify("workspace/didChangeWatchedFiles", {"changes": [{"uri": uri(library), "type": 2}]})
    assert [d["message"] for d in client.diagnostics(document, 1)] == ["unknown task 'lower'"]


def test_an_untitled_document_imports_relative_to_the_working_directory(client: LspClient) -> None:
    text = 'use "programs/lib/moves.dex"\ntask t() {\n  lift(1 mm, 1 s)\n  sink(2 mm)\n}\n'
    document = "untitled:Untitled-1"
    client.notify(
        "textDocument/didOpen",
        {"textDocument": {"uri": document, "languageId": "dexlang", "version": 1, "text": text}},
    )
    client.opened.add(document)
    (diagnostic,) = client.diagnostics(document, 1)
    assert diagnostic["message"] == "unknown task 'sink'"
    assert position(diagnostic) == (3, 2, 3, 6)


@pytest.mark.slow
def test_changes_are_checked_once_typing_pauses(client: LspClient, workspace: Path) -> None:
    text = (workspace / PEG).read_text()
    path = workspace / "programs/typing.dex"
    document = client.open(path, text)
    assert client.diagnostics(document, 1) == []
    for version in range(2, 7):  # five keystrokes in quick succession
        client.change(document, text.replace("mass 50 g", f"mass {version}0 gg"), version)
    (diagnostic,) = client.diagnostics(document, 6)
    assert diagnostic["message"].startswith("unexpected 'gg'")
    time.sleep(0.5)
    assert client.published_versions(document) == []  # versions 2-5 were never checked


@pytest.mark.slow
def test_a_client_without_related_information_gets_the_hint_in_the_message(workspace: Path) -> None:
    capabilities = default_capabilities(related_information=False)
    capabilities["general"] = {"positionEncodings": ["utf-8", "utf-16"]}
    lsp = LspClient(workspace, capabilities)
    try:
        assert lsp.initialize_result["capabilities"]["positionEncoding"] == "utf-8"
        text = 'hand h from urdf "h\U0001f600.urdf" { finger ff tip_frame "tip" radius 8 zz }\n'
        (diagnostic,) = lsp.diagnostics(lsp.open(workspace / "programs/utf8.dex", text), 1)
        message, hint = diagnostic["message"].split("\n")
        assert message.startswith("unexpected 'zz'")
        assert hint == "hint: 'zz' is not a unit; units are: um mm cm m deg rad ms s min mN N kN mg g kg"
        assert "relatedInformation" not in diagnostic
        assert diagnostic["range"]["start"]["character"] == len(text[: text.index("zz")].encode("utf-8"))
    finally:
        assert lsp.close() == 0


@pytest.mark.slow
@pytest.mark.parametrize("argv", [["lsp", "--help"]])
def test_dex_lsp_is_a_subcommand(argv: list[str]) -> None:
    run = subprocess.run(
        [sys.executable, "-m", "dexlang", *argv], capture_output=True, text=True, check=False
    )
    assert run.returncode == 0 and "Language Server Protocol" in run.stdout
