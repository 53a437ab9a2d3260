"""Fixtures of the kinematic-core tests.

The helpers (sec. 7 Karlsruhe HandDef from the report's numbers, objects, grasps, test paths)
live in ``kinematics_testlib.py`` beside this file, which is put on ``sys.path`` here.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from kinematics_testlib import karlsruhe_hand

from dexlang.compiled.ir import HandDef
from dexlang.kinematics import HandModel


@pytest.fixture(scope="session")
def karlsruhe() -> HandDef:
    """The sec. 7 Karlsruhe hand: bases, A_b,h, l1 = 20, l2 = 55, l3 = 54 mm, r = 10 mm."""
    return karlsruhe_hand()


@pytest.fixture(scope="session")
def karlsruhe_model(karlsruhe: HandDef) -> HandModel:
    return HandModel.from_def(karlsruhe)
