"""Fixtures of the runtime tests: plans planned once per test session."""

from collections.abc import Callable
from pathlib import Path

import pytest

from dexlang.compiler import compile_file
from dexlang.plan import Plan, plan_to_json
from dexlang.runtime import plan_program


@pytest.fixture(scope="session")
def planned() -> Callable[[Path], Plan]:
    """``planned(path)``: the plan of ``path`` as the runtime builds it (planned once, must be ok)."""
    plans: dict[Path, Plan] = {}

    def get(path: Path) -> Plan:
        if path not in plans:
            plan = plan_program(compile_file(path))
            assert plan.ok, plan.error.render()
            plans[path] = plan
        return plans[path]

    return get


@pytest.fixture(scope="session")
def plan_json(planned) -> Callable[[Path], dict]:
    """``plan_json(path)``: the JSON form of ``planned(path)``, what a plan file holds."""
    plans: dict[Path, dict] = {}

    def get(path: Path) -> dict:
        if path not in plans:
            plans[path] = plan_to_json(planned(path))
        return plans[path]

    return get
