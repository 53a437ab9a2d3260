"""Resource limits checked before the work they bound, each with its own diagnostic, and the
README's "Limits" section listing every one of them (issue 10)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from dexlang import limits
from dexlang.compiler import compile_source
from dexlang.errors import SourceErrors
from dexlang.limits import MAX_CALL_DEPTH, MAX_ITERATIONS, MAX_MOVES, MAX_SPECTRUM_RUNS
from dexlang.semantics import check_source

ROOT = Path(__file__).resolve().parents[2]
BASE = (
    "use hands.karlsruhe\nobject peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }\n"
    "environment { hole h1 at (0, 0, -260) mm diameter 18.2 mm depth 40 mm stiffness 50 N/mm mu 0.15 }\n"
    "grasp g {\n  contact f1 on side(90 deg, 0 mm) model PF mu 0.4 fmax 5 N\n"
    "  contact f2 on side(210 deg, 0 mm) model PF mu 0.4 fmax 5 N\n}\n"
    "task mv() { FREE_MOVE translate (0, 0, -1) mm over 1 s force weight }\n"
)
MOVE = "FREE_MOVE translate (0, 0, -1) mm over 1 s force weight"


def rendered(text: str, *, compile_it: bool = False) -> str:
    with pytest.raises(SourceErrors) as info:
        (compile_source if compile_it else check_source)(text, "lim.dex")
    return info.value.render()


def program(body: str) -> str:
    return BASE + f"task main() {{ grasp g\n{body}\n}}\nrun main()\n"


@pytest.mark.parametrize("body", ["repeat 1000000000 { }", "repeat 1000000000 { grasp g }"])
@pytest.mark.parametrize("compile_it", [False, True])
def test_huge_repeat_counts_are_refused_at_check_time(body: str, compile_it: bool) -> None:
    """These passed `check` and then spun forever in `compile` and `run`."""
    start = time.perf_counter()
    assert rendered(program(body), compile_it=compile_it).splitlines() == [
        "lim.dex:10:8: error: this repeat makes 1,000,000,000 repeat iterations "
        f"(a program may make {MAX_ITERATIONS:,})",
        f"    {body}",
        "           ^^^^^^^^^^",
        "hint: lower the repeat counts",
    ]
    assert time.perf_counter() - start < 5


def test_nested_repeat_counts_multiply() -> None:
    text = program("repeat 1000 { repeat 1000 { repeat 2 { grasp g } } }")
    assert rendered(text).splitlines()[0] == (
        "lim.dex:10:8: error: this repeat makes 3,001,000 repeat iterations (a program may make 1,000,000)"
    )
    deep = program("repeat 1000000000000 { repeat 999999 { } }")
    assert "this repeat makes about 10^18 repeat iterations" in rendered(deep)


def test_deeply_nested_repeats_are_checked_in_time_linear_in_their_statements() -> None:
    """Each repeat is walked once per call and grasp: 60 nested ``repeat 2`` used to mean 2^60
    walks of the innermost body."""
    start = time.perf_counter()
    text = program("repeat 2 { grasp g " * 60 + "}" * 60)
    assert "repeat iterations (a program may make 1,000,000)" in rendered(text)
    alternating = program("repeat 2 { repeat 2 { grasp g } grasp g } " * 30)
    check_source(alternating, "alt.dex")
    assert time.perf_counter() - start < 5


def test_moves_are_counted_through_calls_at_check_time() -> None:
    text = program(f"repeat 1000 {{ repeat {MAX_MOVES // 1000 + 1} {{ mv() }} }}")
    assert rendered(text).splitlines()[0] == (
        f"lim.dex:10:8: error: this repeat expands to 201,000 moves (a program may have {MAX_MOVES:,})"
    )


def test_totals_beyond_the_limit_are_reported_at_the_run() -> None:
    half = MAX_ITERATIONS // 2 + 1
    text = program(f"repeat {half} {{ grasp g }}\nrepeat {half} {{ grasp g }}")
    assert rendered(text).splitlines()[:3] == [
        f"lim.dex:13:1: error: this program makes {2 * half:,} repeat iterations (a program may make 1,000,000)",
        "    run main()",
        "    ^^^^^^^^^^",
    ]


def test_a_repeat_within_the_limits_compiles_all_its_moves() -> None:
    compiled = compile_source(program("repeat 3 { repeat 2 { mv() } }"), "ok.dex")
    assert len(compiled.moves) == 6


def chain(length: int) -> str:
    tasks = "".join(f"task t{i}() {{ t{i + 1}() }}\n" for i in range(length))
    return BASE + tasks + f"task t{length}() {{ {MOVE} }}\ntask main() {{ grasp g\n t0() }}\nrun main()\n"


def test_a_long_chain_of_task_calls_is_one_positioned_error() -> None:
    """A chain of 326 calls (not recursive) raised RecursionError."""
    lines = rendered(chain(326)).splitlines()
    assert (
        lines[0]
        == f"lim.dex:{9 + MAX_CALL_DEPTH - 2}:14: error: task calls nest more than 64 deep through this call"
    )
    assert lines[3] == (
        "hint: the chain of calls: main -> t0 -> t1 -> ... -> t61 -> t62 -> t63; call fewer tasks inside each other"
    )
    assert sum(line.startswith("lim.dex:") for line in lines) == 1


def test_calls_up_to_the_depth_limit_compile() -> None:
    assert len(compile_source(chain(MAX_CALL_DEPTH - 2), "ok.dex").moves) == 1  # main + 63 tasks


def test_a_task_first_walked_shallow_is_still_too_deep_when_reached_deeper() -> None:
    """The check walk remembers calls it walked; the depth below them counts where they recur."""
    tasks = "".join(f"task t{i}() {{ t{i + 1}() }}\n" for i in range(70))
    text = BASE + tasks + f"task t70() {{ {MOVE} }}\ntask main() {{ grasp g\n t40()\n t0() }}\nrun main()\n"
    assert "task calls nest more than 64 deep" in rendered(text)


def test_spectrum_runs_are_bounded_at_check_time() -> None:
    """runs 1000000000 asked for 22 GiB in the simulator."""
    text = program(
        "COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force spectrum(h1, x [-1, 1] mm, runs 1000000000)\n"
        " stiffness lateral 1 N/mm angular 100 N*mm/rad"
    )
    lines = rendered(text).splitlines()
    assert lines[0] == (
        f"lim.dex:10:87: error: a spectrum may ask for {MAX_SPECTRUM_RUNS:,} simulator runs, not 1,000,000,000"
    )
    assert lines[2].endswith("^" * len("1000000000"))


def test_a_move_shorter_than_the_default_step_is_one_step() -> None:
    """It raised IndexError in the move reader."""
    (move,) = compile_source(program("FREE_MOVE translate (0,0,-1) mm over 5 ms force weight"), "s.dex").moves
    assert move.motion.time_law.dt == pytest.approx(0.005)
    assert len(move.trajectory.times) == 2
    assert "the step 0.02 s is longer than the move (0.005 s)" in rendered(
        program("FREE_MOVE translate (0,0,-1) mm over 5 ms step 20 ms force weight")
    )


@pytest.mark.parametrize(
    ("motion", "column", "value"),
    [
        ("rotate 10 deg about (0, 0, 1) at 1e-320 deg/s step 1 deg", 44, "9.90602e-321 deg/s"),
        ("rotate 10 deg about (0, 0, 1) at 1e-320 deg/s", 44, "9.90602e-321 deg/s"),
        ("translate (0, 0, -1) mm at 1e-320 mm/s", 38, "9.88131e-321 mm/s"),
        ("translate (0, 0, -1) mm over 1 s step 1e-320 mm", 49, "9.88131e-321 mm"),
    ],
)
def test_tiny_positive_values_are_refused_at_check_time(motion: str, column: int, value: str) -> None:
    """`at 1e-320 deg/s` reached int(NaN) in the compiler; ``mu_n 1e-320 mm`` divided by zero
    in the force core (found by the fuzz test)."""
    assert rendered(program(f"FREE_MOVE {motion} force weight")).splitlines()[0] == (
        f"lim.dex:10:{column}: error: the {'step' if 'step 1e' in motion else 'speed'} is too small "
        f"to be used: {value} (at least 1e-12 in SI units)"
    )


@pytest.mark.parametrize(
    ("motion", "column", "what", "value"),
    [
        ("rotate 1e-320 deg about (0, 0, 1) at 20 deg/s", 18, "angle", "9.90602e-321 deg"),
        ("rotate -1e-320 deg about (0, 0, 1) over 1 s", 18, "angle", "-9.90602e-321 deg"),
        (
            "screw axis (0, 0, 1) angle 10 deg distance 1e-320 mm over 1 s",
            54,
            "screw distance",
            "9.88131e-321 mm",
        ),
    ],
)
def test_tiny_angles_and_screw_distances_are_refused_at_check_time(
    motion: str, column: int, what: str, value: str
) -> None:
    """`rotate 1e-320 deg at 20 deg/s` lasted 3e-323 s and its rate overflowed to infinity in the
    time law (found by the fuzz test); an amount to move is 0 or at least MIN_POSITIVE in size."""
    assert rendered(program(f"FREE_MOVE {motion} force weight")).splitlines()[0] == (
        f"lim.dex:10:{column}: error: the {what} is too small to be used: {value} "
        "(at least 1e-12 in SI units in size, or 0)"
    )


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            "cylinder radius 9 mm length 120 mm",
            "ellipsoid semi_axes (1e-320, 30, 40) mm",
            "lim.dex:2:34: error: the semi_axes is too small to be used: 9.88131e-321 mm "
            "(every component at least 1e-12 in SI units)",
        ),
        (
            "cylinder radius 9 mm length 120 mm",
            "box size (40, 0, 40) mm",
            "lim.dex:2:23: error: every component of the size must be positive, got 0 mm",
        ),
        (
            "cylinder radius 9 mm length 120 mm",
            "box size (40, 40, -1) mm",
            "lim.dex:2:23: error: every component of the size must be positive, got -1 mm",
        ),
    ],
)
def test_tiny_or_negative_sizes_are_refused_at_check_time(old: str, new: str, expected: str) -> None:
    """A semi-axis of 1e-320 mm overflowed the ellipsoid's normal (1 / a) at the first grasp
    (found by the fuzz test); every component of a size is at least MIN_POSITIVE."""
    assert rendered(program(MOVE).replace(old, new)).splitlines()[0] == expected


def test_a_stiffness_diagonal_needs_every_component_positive() -> None:
    stiff = "stiffness diagonal (0.5, 0, 0.2) N/mm, (300, 300, 300) N*mm/rad"
    move = f"COMPLIANT_MOVE translate (0, 0, -1) mm over 1 s force weight {stiff}"
    assert rendered(program(move)).splitlines()[0] == (
        "lim.dex:10:81: error: every component of the translational diagonal must be positive, got 0 N/mm"
    )


@pytest.mark.parametrize(
    ("motion", "samples"),
    [
        ("rotate 10 deg about (0, 0, 1) at 1e-9 deg/s", "1.87e+12"),
        ("translate (0, 0, -1) mm at 1e-9 mm/s", "1.87e+11"),
    ],
)
def test_slow_speeds_are_too_many_samples_in_both_forms(motion: str, samples: str) -> None:
    lines = rendered(program(f"FREE_MOVE {motion} force weight"), compile_it=True).splitlines()
    assert (
        lines[0] == f"lim.dex:10:1: error: this move would have {samples} samples (a move may have 200,000)"
    )
    assert lines[3] == "hint: give a larger 'step', a shorter move or a higher speed"


def test_sample_counts_are_named() -> None:
    lines = rendered(program("FREE_MOVE translate (0, 0, -1) mm over 10000 s force weight"), compile_it=True)
    assert (
        lines.splitlines()[0]
        == "lim.dex:10:1: error: this move would have 1e+06 samples (a move may have 200,000)"
    )


def test_the_readme_lists_every_limit_with_its_value() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("## Limits") :]
    section = section[: section.find("\n## ", 4)] if "\n## " in section[4:] else section
    for name in limits.__all__:
        value = getattr(limits, name)
        row = next((line for line in section.splitlines() if f"`{name}`" in line), None)
        assert row is not None, f"{name} is not in the README's Limits section"
        shown = (
            f"{value:,}" if isinstance(value, int) else f"{value:.0e}".replace("e+", "e").replace("e-0", "e-")
        )
        assert f"| {shown} |" in row, f"the README gives {name} another value than {shown}: {row}"
