"""The fuzz tests' helpers live in ``fuzz_testlib.py`` beside this file, put on ``sys.path`` here."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
