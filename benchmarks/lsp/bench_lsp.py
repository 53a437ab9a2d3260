"""The language server's latency as an editor sees it (issue 14): a real ``dex lsp`` process
over stdio, driven by the tests' JSON-RPC client (``tests/lsp/lsp_client.py``).

    .venv/bin/python benchmarks/lsp/bench_lsp.py [--repeats 20]

Printed, each the median over ``repeats`` (ms): the server's start (process to the
``initialize`` answer), the diagnostics of ``programs/peg_in_hole.dex`` after an edit (the
change sent to its ``publishDiagnostics``, the server's typing pause included and then said
apart), a completion after ``finger(``-like context (the units after a number), and a hover on
a constant.  The baseline a user would otherwise have is ``dex check`` on the saved file, a
whole process each time; its median is printed in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "lsp"))

from lsp_client import LspClient  # noqa: E402

from dexlang.lsp.server import DEBOUNCE  # noqa: E402

PEG = ROOT / "programs" / "peg_in_hole.dex"


def _position(text: str, needle: str, offset: int = 0) -> tuple[int, int]:
    index = text.index(needle) + offset
    line = text.count("\n", 0, index)
    return line, index - (text.rfind("\n", 0, index) + 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    repeats = parser.parse_args().repeats
    starts = []
    for _ in range(5):
        t0 = time.perf_counter()
        client = LspClient(ROOT)
        starts.append(time.perf_counter() - t0)
        client.close()
    client = LspClient(ROOT)
    text = PEG.read_text()
    document = client.open(PEG, text)
    client.diagnostics(document, 1)
    diagnostics = []
    for version in range(2, 2 + repeats):
        edited = text.replace("const peg_radius = 10 mm", f"const peg_radius = {10 + version % 2} mm")
        t0 = time.perf_counter()
        client.change(document, edited, version)
        client.diagnostics(document, version)
        diagnostics.append(time.perf_counter() - t0)
    line, column = _position(text, "const peg_length = 120 ", len("const peg_length = 120 "))
    completions, hovers = [], []
    hover_at = _position(text, "peg_radius", 2)
    for _ in range(repeats):
        t0 = time.perf_counter()
        client.at("textDocument/completion", document, line, column)
        completions.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        client.at("textDocument/hover", document, *hover_at)
        hovers.append(time.perf_counter() - t0)
    client.close()
    checks = []
    for _ in range(5):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "dexlang", "check", str(PEG)], check=True, capture_output=True)
        checks.append(time.perf_counter() - t0)

    def ms(values: list[float]) -> str:
        return f"{1e3 * statistics.median(values):8.1f} ms"

    print(f"server start (to initialize)      : {ms(starts)}")
    print(
        f"diagnostics after an edit         : {ms(diagnostics)}  (of which the typing pause "
        f"{1e3 * DEBOUNCE:.0f} ms)"
    )
    print(f"completion (units after a number) : {ms(completions)}")
    print(f"hover on a constant               : {ms(hovers)}")
    print(f"baseline: dex check, whole process: {ms(checks)}")


if __name__ == "__main__":
    main()
