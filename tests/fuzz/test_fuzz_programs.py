"""Issue 10, made to stay fixed: mutated shipped programs through check, compile and a short
run (and through a REPL session), failing on any exception that is not a DexError, an exit
status other than 1 or 2, a NaN or infinity in a compiled program or a plan, a numpy
RuntimeWarning, and a caret under text that is not its line (``fuzz_testlib``).  Seeded, each case time-bounded.

The fast variant (a few hundred cases) runs in every test run; the ``slow`` one runs 10,000
cases (about three minutes on one core: most cases end at check, each distinct compiled program
is run once).
"""

from __future__ import annotations

import pytest
from fuzz_testlib import Case, cases, run_case, run_feed
from hypothesis import HealthCheck, given, seed, settings

#: A numpy RuntimeWarning inside dexlang (an overflow, a division by zero, an invalid value) is a
#: NaN or an infinity on its way, or a user's stderr full of warnings: an error of the case.
pytestmark = [pytest.mark.slow, pytest.mark.filterwarnings("error::RuntimeWarning")]


SEED = 20260610
_COMMON = {
    "deadline": None,
    "database": None,
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
}


def _assert_fine(outcome_failure: str | None, case: Case) -> None:
    assert outcome_failure is None, f"{case!r}\n{outcome_failure}"


@seed(SEED)
@settings(max_examples=300, **_COMMON)
@given(cases())
def test_mutated_programs_fast(case: Case) -> None:
    _assert_fine(run_case(case).failure, case)


@seed(SEED + 1)
@settings(max_examples=150, **_COMMON)
@given(cases())
def test_mutated_programs_fed_to_a_session(case: Case) -> None:
    _assert_fine(run_feed(case).failure, case)


@pytest.mark.slow
@seed(SEED + 2)
@settings(max_examples=10_000, **_COMMON)
@given(cases())
def test_mutated_programs_slow(case: Case) -> None:
    _assert_fine(run_case(case).failure, case)
