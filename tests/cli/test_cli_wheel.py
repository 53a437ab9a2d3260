"""The installed wheel: build it, install it into a fresh virtual environment outside the
checkout, and run ``dex check`` there on a program that imports the stdlib.

No network: the wheel is installed with ``--no-deps`` and the fresh environment sees the
current environment's packages (lark, numpy, scipy, ...) through a ``.pth`` path line, which
does not activate the checkout's editable install.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

PROGRAM = """use hands.karlsruhe
object peg { cylinder radius 9 mm length 120 mm mass 50 g at (0, 0, -160) mm }
grasp g {
  contact f1 on side(90 deg, -20 mm) model PF mu 0.4 fmax 10 N
  contact f2 on side(210 deg, -20 mm) model PF mu 0.4 fmax 10 N
  contact f3 on side(330 deg, -20 mm) model PF mu 0.4 fmax 10 N
}
task main() {
  grasp g
  FREE_MOVE translate (0, 0, -10) mm over 1 s force weight
}
run main()
"""


def _run(*args: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, cwd=cwd, timeout=300)


@pytest.mark.slow
def test_wheel_installs_and_checks_a_stdlib_program(tmp_path: Path) -> None:
    dist = tmp_path / "dist"
    # With the build backend at hand, build without an isolated (downloaded) build environment.
    isolation = ["--no-build-isolation"] if importlib.util.find_spec("hatchling") else []
    built = _run(
        sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", *isolation, "-w", dist, ROOT, cwd=tmp_path
    )
    assert built.returncode == 0, built.stderr
    (wheel,) = dist.glob("dexlang-*.whl")

    env_dir = tmp_path / "env"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    purelib = _run(
        python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])", cwd=tmp_path
    ).stdout.strip()
    (Path(purelib) / "outer_env.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    installed = _run(
        sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "-q", wheel, cwd=tmp_path
    )
    assert installed.returncode == 0, installed.stderr

    where = _run(
        python,
        "-c",
        "import dexlang, dexlang.resources as r; "
        "print(dexlang.__file__); print(r.grammar_dir()); print(r.stdlib_dir())",
        cwd=tmp_path,
    )
    assert where.returncode == 0, where.stderr
    module, grammar, stdlib = where.stdout.split()
    for path in (module, grammar, stdlib):
        assert Path(path).is_relative_to(env_dir), path
    assert grammar.endswith("_data/grammar") and stdlib.endswith("_data/stdlib")

    work = tmp_path / "work"
    work.mkdir()
    (work / "prog.dex").write_text(PROGRAM)
    checked = _run(env_dir / "bin" / "dex", "check", "prog.dex", cwd=work)
    assert checked.returncode == 0, checked.stderr
    assert checked.stdout == "ok: prog.dex\n"
    compiled = _run(env_dir / "bin" / "dex", "compile", "prog.dex", cwd=work)
    assert compiled.returncode == 0, compiled.stderr
    assert "1 move(s)" in compiled.stdout
