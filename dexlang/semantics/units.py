"""Dimensioned values: :class:`Quantity`, a value in SI (m, kg, s, rad) with its dimension.

The dimensions, their names in words and the unit table are :mod:`dexlang.dimensions` (the one
list of unit names, shared with the syntax stage).
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct

from dexlang.dimensions import Dim, dim_name

__all__ = ["Quantity"]


class Quantity(Struct, frozen=True, eq=False):
    """A dimensioned value in SI.

    ``kind``: ``scalar`` (``value`` a float), ``vector`` (``(a, b, c)``, a 1-D array),
    ``list`` (``[a, b]``: an interval or a row, 1-D array) or ``matrix`` (a 2-D array).
    ``dim`` None means unknown (a task parameter checked without arguments): every check
    that needs the dimension or the value is skipped for it.
    """

    value: float | np.ndarray
    dim: Dim | None
    kind: str = "scalar"

    @property
    def known(self) -> bool:
        """Whether the dimension is known."""
        return self.dim is not None

    @property
    def dimension(self) -> Dim:
        """The dimension, where it is known (checked with :attr:`known` before)."""
        assert self.dim is not None, "the dimension of an unknown value"
        return self.dim

    @property
    def array(self) -> np.ndarray:
        """The value of a vector, list or matrix."""
        assert isinstance(self.value, np.ndarray), f"a {self.kind} has no array"
        return self.value

    def key(self) -> tuple:
        """A hashable identity (for memoising checks per argument values)."""
        raw = self.value.tobytes() if isinstance(self.value, np.ndarray) else self.value
        return (raw, self.dim, self.kind)

    def describe(self) -> str:
        """The value's dimension and shape in words."""
        if self.kind in ("scalar", "any"):
            return dim_name(self.dim)
        return f"a {self.kind} of {dim_name(self.dim, plural=True)}"
