"""Test-suite wide settings.

Hypothesis: no per-example deadline (the machines have 2 shared cores, and a slow example is
not a failure of the property), and in CI (``CI`` set) derandomised so that a red run can be
reproduced exactly.
"""

import os

from hypothesis import settings

settings.register_profile("dexlang", deadline=None, print_blob=True)
settings.register_profile("ci", parent=settings.get_profile("dexlang"), derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "dexlang")
