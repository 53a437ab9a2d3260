"""A plan that goes on with more moves (Executor.extend, the REPL's moves typed one by one) is
the plan of all the moves at once, to the last number of its JSON; an extension undone
(checkpoint, restore) leaves nothing behind."""

from pathlib import Path

import pytest
from msgspec.structs import replace

from dexlang.compiler import compile_file
from dexlang.plan import plan_to_json
from dexlang.runtime import plan_program
from dexlang.runtime.executor import Executor

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = [ROOT / "programs" / "peg_in_hole.dex", Path(__file__).parent / "programs" / "regrasp_pair.dex"]


def _split(program, k):
    return replace(program, moves=program.moves[:k]), replace(program, moves=program.moves[k:])


@pytest.mark.slow
@pytest.mark.parametrize("path", PROGRAMS, ids=lambda p: p.name)
def test_a_plan_extended_move_by_move_is_the_plan_of_all_the_moves(path: Path) -> None:
    program = compile_file(path)
    whole = plan_to_json(plan_program(program))
    executor = Executor(replace(program, moves=()))
    assert executor.run().moves == []
    for move in program.moves:  # the peg's guarded move and the pair's regrasp go on, too
        executor.extend(replace(program, moves=(move,)))
    assert plan_to_json(executor.plan) == whole


@pytest.mark.slow
def test_an_extension_undone_leaves_the_plan_as_it_was_and_it_goes_on_the_same() -> None:
    program = compile_file(PROGRAMS[0])
    whole = plan_to_json(plan_program(program))
    first, rest = _split(program, 1)
    executor = Executor(first)
    executor.run()
    before = plan_to_json(executor.plan)
    checkpoint = executor.checkpoint()
    executor.extend(replace(program, moves=program.moves[1:2]))
    executor.restore(checkpoint)
    assert plan_to_json(executor.plan) == before
    executor.extend(rest)
    assert plan_to_json(executor.plan) == whole


@pytest.mark.slow
def test_an_extension_stopped_midway_is_undone() -> None:
    """An exception out of the executor's loop (Ctrl-C) mid-move: restore() takes it all back."""
    program = compile_file(PROGRAMS[0])
    whole = plan_to_json(plan_program(program))
    first, rest = _split(program, 1)
    executor = Executor(first)
    executor.run()
    checkpoint = executor.checkpoint()

    def stop(steps: int) -> None:
        if executor.recorded > 200:
            raise KeyboardInterrupt

    executor.on_step = stop
    with pytest.raises(KeyboardInterrupt):
        executor.extend(rest)
    assert len(executor.plan.moves) == 2 and executor.recorded > 200  # stopped inside touch()
    executor.restore(checkpoint)
    assert executor.on_step is None and len(executor.plan.moves) == 1
    executor.extend(rest)
    assert plan_to_json(executor.plan) == whole


def test_extend_refuses_another_world_a_gap_in_the_moves_and_a_failed_plan() -> None:
    program = compile_file(PROGRAMS[0])
    executor = Executor(_split(program, 1)[0])
    executor.run()
    with pytest.raises(ValueError, match="hand, object or environment"):
        executor.extend(compile_file(PROGRAMS[0]))  # equal, but compiled again: not the same objects
    with pytest.raises(ValueError, match="go on from move 1, not 2"):
        executor.extend(replace(program, moves=program.moves[2:]))
    collision = compile_file(Path(__file__).parent / "programs" / "free_collision.dex")
    failed = Executor(collision)
    assert failed.run().status == "failed"
    with pytest.raises(ValueError, match="failed or was cut short"):
        failed.extend(replace(collision, moves=()))
