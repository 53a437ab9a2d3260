"""Fixtures of the runtime tests: plans planned once per test session."""

from collections.abc import Callable
from pathlib import Path

import pytest

from dexlang.compiler import compile_file
from dexlang.plan import plan_to_json
from dexlang.runtime import plan_program


@pytest.fixture(scope="session")
def plan_json() -> Callable[[Path], dict]:
    """``plan_json(path)``: the JSON form of the plan of ``path`` (planned once, must be ok)."""
    plans: dict[Path, dict] = {}

    def get(path: Path) -> dict:
        if path not in plans:
            plan = plan_program(compile_file(path))
            assert plan.ok, plan.error.render()
            plans[path] = plan_to_json(plan)
        return plans[path]

    return get
