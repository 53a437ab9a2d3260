"""Writing a plan file: one ``write`` call per chunk of steps against pieces of at most 1 MiB.

    .venv/bin/python benchmarks/runtime/bench_file_writes.py [--factor 20] [--dir DIR] [--rounds 3]

A chunk of :data:`~dexlang.plan.writer.CHUNK_ROWS` steps is about 9 MB of JSON.  Handed to the
file in one ``write`` call, a new file on this project's VM (ext4 on a virtio disk) costs the
kernel far more than the same bytes in pieces.  This benchmark shows it twice, in files created
anew in a temporary folder in ``--dir`` (default ``/tmp``'s file system), each kept until the
end as a plan file is (the pages of a file deleted at once are cheap to take again, which would
hide the cost):

* raw bytes: 44 MB (a 10,000-step plan's size) written in pieces of 64 KiB to the whole;
* the plan writer on ``programs/peg_in_hole.dex`` with its steps divided by ``--factor``
  (default 20: about 10,000 steps), with :data:`~dexlang.plan.writer.WRITE_PIECE` as shipped and
  set to a whole chunk (the baseline: one ``write`` per chunk), and into ``/dev/null`` (the
  formatting alone).

Each figure is the least of ``--rounds`` (wall time), the cases interleaved; the ratios are
against the baseline.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import tempfile
import time
from pathlib import Path

from dexlang.compiler import compile_file
from dexlang.kinematics import HandModel
from dexlang.plan import writer
from dexlang.runtime import plan_program

__all__ = ["main"]

ROOT = Path(__file__).resolve().parents[2]
RAW_BYTES = 44 * (1 << 20)


def _variant(factor: float, folder: Path) -> Path:
    """``bench_plan_scaling.py``'s variant of the peg program, written into ``folder``."""
    spec = importlib.util.spec_from_file_location(
        "scaling", ROOT / "benchmarks/runtime/bench_plan_scaling.py"
    )
    assert spec is not None and spec.loader is not None
    scaling = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(scaling)
    path = folder / f"peg_x{factor:g}.dex"
    path.write_text(scaling.variant_text(factor))
    return path


def _raw_seconds(data: bytes, piece: int, target: Path) -> float:
    view = memoryview(data)
    start = time.perf_counter()
    with target.open("wb") as out:
        for k in range(0, len(view), piece):
            out.write(view[k : k + piece])
    return time.perf_counter() - start


def _plan_seconds(plan, piece: int, target: Path) -> float:
    kept = writer.WRITE_PIECE
    writer.WRITE_PIECE = piece
    try:
        start = time.perf_counter()
        with target.open("w", encoding="utf-8") as out:
            writer.write_plan(plan, out)
        return time.perf_counter() - start
    finally:
        writer.WRITE_PIECE = kept


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--factor", type=float, default=20.0, help="the peg program's step sizes divided by this")
    ap.add_argument("--dir", type=Path, default=Path(tempfile.gettempdir()), help="where the files are made")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(dir=args.dir) as temporary:
        folder = Path(temporary)
        data = os.urandom(1 << 20) * (RAW_BYTES >> 20)
        pieces = [1 << 16, 1 << 18, 1 << 20, 1 << 22, RAW_BYTES]
        raw = dict.fromkeys(pieces, float("inf"))
        for r in range(args.rounds):
            for p in pieces:
                raw[p] = min(raw[p], _raw_seconds(data, p, folder / f"raw{r}_{p}"))
        print(f"raw: {RAW_BYTES / 1e6:.0f} MB into a new file in {args.dir}")
        for p in pieces:
            label = "whole" if p == RAW_BYTES else f"{p >> 10} KiB"
            ratio = raw[RAW_BYTES] / raw[p]
            print(f"  pieces of {label:>9}: {raw[p] * 1e3:7.1f} ms  ({ratio:5.1f}x the speed of one write)")

        program = compile_file(_variant(args.factor, folder))
        plan = plan_program(program, hand_model=HandModel.from_def(program.hand, ROOT / "programs"))
        cases = {
            f"pieces of {writer.WRITE_PIECE >> 10} KiB (shipped)": (writer.WRITE_PIECE, "a"),
            "one write per chunk (baseline)": (sys.maxsize, "b"),
            "into /dev/null (formatting only)": (writer.WRITE_PIECE, None),
        }
        best = dict.fromkeys(cases, float("inf"))
        for r in range(args.rounds):
            for label, (piece, name) in cases.items():
                target = Path(os.devnull) if name is None else folder / f"plan_{name}{r}.json"
                best[label] = min(best[label], _plan_seconds(plan, piece, target))
        baseline = best["one write per chunk (baseline)"]
        print(f"plan writer: {plan.step_count} steps, chunks of {writer.CHUNK_ROWS} steps")
        for label, seconds in best.items():
            print(f"  {label:<34} {seconds * 1e3:7.1f} ms  ({baseline / seconds:4.2f}x the baseline's speed)")


if __name__ == "__main__":
    main()
