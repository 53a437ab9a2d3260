"""Benchmark: parse + check a generated 5,000-line dexlang program (goal: under 1 s).

Run ``python benchmarks/language/bench_parse_check.py [LINES]``.  The program uses the stdlib
Karlsruhe hand, constants, a grasp and many parameterised tasks with all three move kinds,
called from ``main``; the time covers parsing every module and the full semantic check.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from dexlang.semantics.checker import analyse
from dexlang.semantics.modules import load_program

__all__ = ["generate", "measure", "main"]

_HEADER = """use hands.karlsruhe

object peg {
  cylinder radius 9 mm length 120 mm
  mass 50 g
  at (0, 0, -160) mm
}

environment {
  hole hole1 at (0, 0, -260) mm axis (0, 0, 1) diameter 18.2 mm depth 40 mm
       chamfer 3 mm at 45 deg stiffness 50 N/mm mu 0.15 error x 1 mm, phi_y 0.5 deg
}

grasp tripod {
  contact f1 on side(90 deg, -20 mm) model PF mu 0.4 fmax 10 N
  contact f2 on side(210 deg, -20 mm) model PF mu 0.4 fmax 10 N
  contact f3 on side(330 deg, -20 mm) model PF mu 0.4 fmax 10 N
}
"""

_TASK = """
// task {i}: a free, a guarded and a compliant move
const step_{i} = {i} mm / 1000 + 1 mm
task t{i}(h: mm, t: s) {{
  FREE_MOVE translate (0, 0, -h) in hand over t quintic step 20 ms
            force weight
  GUARDED_MOVE rotate 2 deg about (0, 0, 1) through (0, 0, 0) mm in object
               at 10 deg/s trapezoidal step 0.1 deg
               force weight + box {{ fx [0, 550] mN  fz [0, 320] mN }}
               until object.fz > 200 mN or joint(f1, 2).torque > 0.5 N*m timeout 0.2 s
  COMPLIANT_MOVE translate (0, 0, -step_{i}) in hand over 1 s linear step 10 ms
                 force weight + box {{ fx [0, 550] mN  fz [0, 320] mN  my [-33000, 0] mN*mm }}
                 stiffness lateral 0.5 N/mm angular 200 N*mm/rad center (0, 0, -60) mm
                 into hole1
}}
"""
_TASK_LINES = _TASK.count("\n")


def generate(lines: int) -> str:
    """A valid program of about ``lines`` lines."""
    n = max(1, (lines - _HEADER.count("\n") - 8) // (_TASK_LINES + 1))
    body = [_HEADER] + [_TASK.format(i=i) for i in range(n)]
    calls = "\n".join(f"  t{i}(1 mm, 1 s)" for i in range(n))
    body.append(f"\ntask main() {{\n  grasp tripod\n{calls}\n}}\n\nrun main()\n")
    return "".join(body)


def _once(path: Path) -> tuple[float, float]:
    """(parse time, check time) in s of one run: load the program and its imports, check it."""
    start = time.perf_counter()
    loaded = load_program(path)
    parsed = time.perf_counter()
    analyse(loaded.modules, loaded.errors, main=loaded.main, compile_mode=False).raise_errors()
    return parsed - start, time.perf_counter() - parsed


def measure(lines: int = 5000, repeats: int = 3) -> tuple[int, float, float]:
    """(actual line count, parse time, check time) of the fastest of ``repeats`` runs."""
    text = generate(lines)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.dex"
        path.write_text(text, encoding="utf-8")
        _once(path)  # warm up: grammar, imports
        parse_s, check_s = min((_once(path) for _ in range(repeats)), key=sum)
    return text.count("\n"), parse_s, check_s


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    lines = int(args[0]) if args else 5000
    count, parsing, checking = measure(lines)
    seconds = parsing + checking
    verdict = "ok" if seconds < 1.0 else "SLOWER than the 1 s goal"
    print(
        f"parse + check of a {count}-line program: {seconds:.3f} s ({verdict}; "
        f"parse {parsing:.3f} s, check {checking:.3f} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
