"""The plan writer (``dexlang.plan.writer``): steps formatted from the blocks' arrays, a chunk of
rows at a time, are what the records say they are, whatever the chunk size."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

from dexlang.compiler import compile_file
from dexlang.plan import NonFiniteError, Plan, StepView, plan_to_json, read_plan, write_plan, writer
from dexlang.runtime import plan_program

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = Path(__file__).parent / "programs"


def expected_step(view: StepView) -> dict:
    """A step as docs/plan-format.md describes it, from its record (not from the writer)."""
    return {
        "t": view.t,
        "move": view.move,
        "object_pose": {"position": view.object_position.tolist(), "rotation": view.object_rotation.tolist()},
        "joints": [j.tolist() for j in view.joints],
        "fingertips": [
            {"position": p.tolist(), "rotation": r.tolist()}
            for p, r in zip(view.fingertip_position, view.fingertip_rotation, strict=True)
        ],
        "contacts": [
            {
                "finger": c.finger,
                "point": c.point.tolist(),
                "normal": c.normal.tolist(),
                "tip_center": c.tip_center.tolist(),
                "eta": c.eta.tolist(),
                "xi": c.xi.tolist(),
                "gamma": c.gamma,
                "gap": c.gap,
                "frame": c.frame.tolist(),
                "force": c.force.tolist(),
                "force_manipulation": c.force_manipulation.tolist(),
                "force_grasp": c.force_grasp.tolist(),
                "model": c.model,
                "mu": c.mu,
                "mu_n": c.mu_n,
                "fmax": c.fmax,
                "torque_normal": c.torque_normal,
            }
            for c in view.contacts
        ],
        "external_wrench": view.external_wrench.tolist(),
        "lambda": view.lam.tolist(),
        "margin": view.margin,
        "feasible": view.feasible,
        "binding": view.binding,
        "violations": [
            {
                "finger": v.finger,
                "constraint": v.constraint,
                "excess": v.excess,
                "unit": v.unit,
                "vertex": v.vertex,
            }
            for v in view.violations
        ],
        "joint_torques": [None if t is None else t.tolist() for t in view.joint_torques],
        "phase": view.phase,
        "insertion": view.insertion,
    }


@pytest.fixture(scope="module")
def plans(tmp_path_factory) -> list[Plan]:
    """A regrasp (two blocks, a finger without contact, SF torsions), an insertion (phases and
    simulator values) and a grasp too weak for its force area (violations)."""
    tmp = tmp_path_factory.mktemp("writer")
    weak = tmp / "weak.dex"
    weak.write_text((ROOT / "programs" / "peg_in_hole.dex").read_text().replace("fmax 10 N", "fmax 1.5 N"))
    return [
        plan_program(compile_file(p))
        for p in (PROGRAMS / "regrasp_pair.dex", ROOT / "programs" / "peg_in_hole.dex", weak)
    ]


@pytest.mark.slow
@pytest.mark.parametrize("rows", [1, 7, 4096])
def test_written_steps_are_the_records_steps_in_chunks_of_any_size(plans, rows, monkeypatch):
    monkeypatch.setattr(writer, "CHUNK_ROWS", rows)
    kinds = set()
    for plan in plans:
        out = io.StringIO()
        write_plan(plan, out)
        data = json.loads(out.getvalue())
        assert len(data["steps"]) == plan.step_count
        for k, step in enumerate(data["steps"]):
            assert step == expected_step(plan.step(k)), f"step {k} of {plan.program}"
        for s in data["steps"]:
            kinds |= {"violations" if s["violations"] else "none", "insertion" if s["insertion"] else "none"}
            kinds |= {"null torques"} if None in s["joint_torques"] else set()
            kinds |= {"short lambda"} if len(s["lambda"]) < 3 else set()
        assert plan_to_json(plan)["steps"] == data["steps"]
    assert kinds == {
        "violations",
        "insertion",
        "none",
        "null torques",
        "short lambda",
    }  # every kind was written


@pytest.mark.slow
def test_a_written_plan_reads_back_into_the_same_arrays(plans, tmp_path):
    for plan in plans:
        path = tmp_path / "plan.json"
        with path.open("w") as out:
            write_plan(plan, out)
        back = read_plan(path)
        assert [len(b) for b in back.blocks] == [len(b) for b in plan.blocks]
        for a, b in zip(plan.blocks, back.blocks, strict=True):
            for name in ("t", "joints", "frame", "force", "lam", "margin", "joint_torques", "insertion"):
                np.testing.assert_array_equal(getattr(b, name), getattr(a, name), err_msg=name)


@pytest.mark.slow
@pytest.mark.parametrize(("encoding", "newline"), [("utf-8", ""), ("latin-1", ""), ("utf-8", "\r\n")])
def test_a_binary_stream_gets_the_text_of_a_text_stream(plans, encoding, newline):
    """Under a UTF-8 text stream the bytes are written to its buffer (after what the stream
    held, the line end through its newline translation); any other stream gets the same text
    through its own encoding."""
    for plan in plans:
        text = io.StringIO()  # no buffer: the text path
        write_plan(plan, text)
        raw = io.BytesIO()
        stream = io.TextIOWrapper(raw, encoding=encoding, newline=newline)
        stream.write("before ")
        write_plan(plan, stream)
        stream.flush()
        expected = "before " + text.getvalue()
        assert raw.getvalue().decode(encoding) == (expected.replace("\n", "\r\n") if newline else expected)


class _RecordingBytes(io.BytesIO):
    """A binary stream that remembers the size of every ``write``."""

    def __init__(self) -> None:
        super().__init__()
        self.sizes: list[int] = []

    def write(self, data) -> int:  # type: ignore[override]
        self.sizes.append(len(data))
        return super().write(data)


@pytest.mark.parametrize("encoding", ["utf-8", "latin-1"])
def test_no_write_call_gets_more_than_a_piece(plans, monkeypatch, encoding):
    """The steps reach the stream in pieces of at most WRITE_PIECE bytes (one chunk of steps
    handed over whole is many MB, which a new file on ext4 takes far more slowly), and the text
    is the same as written whole."""
    whole = io.StringIO()
    write_plan(plans[1], whole)
    monkeypatch.setattr(writer, "WRITE_PIECE", 4096)
    raw = _RecordingBytes()
    stream = io.TextIOWrapper(raw, encoding=encoding, write_through=True)
    write_plan(plans[1], stream)
    stream.flush()
    assert raw.getvalue().decode(encoding) == whole.getvalue()
    assert len(raw.getvalue()) > 100 * 4096 and max(raw.sizes) <= 4096


@pytest.mark.slow
def test_indent_writes_the_same_plan_indented(plans):
    out, indented = io.StringIO(), io.StringIO()
    write_plan(plans[0], out)
    write_plan(plans[0], indented, indent=1)
    assert "\n " in indented.getvalue() and json.loads(indented.getvalue()) == json.loads(out.getvalue())


def test_a_nan_is_refused_with_its_step(plans):
    plan = plans[0]
    block = plan.blocks[-1]
    kept = block.force.copy()
    block.force[3, 1, 2] = np.nan
    try:
        with pytest.raises(NonFiniteError, match=f"non-finite force at plan step {len(plan.blocks[0]) + 3}"):
            write_plan(plan, io.StringIO())
    finally:
        block.force[:] = kept


def test_rows_with_fewer_internal_forces_than_their_block_write_only_theirs(plans, monkeypatch):
    """Steps of one block may have lambdas of different sizes (grip ranks): each writes its own."""
    monkeypatch.setattr(writer, "CHUNK_ROWS", 4)
    block = plans[1].blocks[0]
    kept = block.lam_size.copy()
    block.lam_size[[2, 5]] = [1, 0]
    try:
        steps = plan_to_json(plans[1])["steps"]
    finally:
        block.lam_size[:] = kept
    assert steps[2]["lambda"] == [block.lam[2, 0]] and steps[5]["lambda"] == []
    assert steps[3]["lambda"] == block.lam[3].tolist() and len(steps[3]["lambda"]) == 3


def test_the_packages_writer_and_reader_names_are_theirs() -> None:
    """``dexlang.plan`` imports its writer and reader at their first use (PEP 562): the names it
    gives are the modules' own, and a name it does not have is an AttributeError."""
    import dexlang.plan
    from dexlang.plan import reader, writer

    for name in ("write_plan", "plan_to_json", "check_finite", "NonFiniteError"):
        assert getattr(dexlang.plan, name) is getattr(writer, name)
    for name in ("read_plan", "PlanFormatError"):
        assert getattr(dexlang.plan, name) is getattr(reader, name)
    assert set(dexlang.plan.__all__) <= set(dir(dexlang.plan)) | set(dexlang.plan._LATER)
    with pytest.raises(AttributeError, match="has no attribute 'nothing'"):
        dexlang.plan.nothing  # noqa: B018
