"""``dex show hand NAME|FILE [--plot DIR]``: a hand's layout as a table and a picture.

Modules: :mod:`~dexlang.handview.load` (a stdlib hand name or a ``.dex`` file to the hands it
defines or imports), :mod:`~dexlang.handview.layout` (each finger's base, pointing direction,
joints and limits from the real Pinocchio model), :mod:`~dexlang.handview.table` (the printed
tables), :mod:`~dexlang.handview.workspace` (fingertip-centre positions sampled over the joint
ranges), :mod:`~dexlang.handview.figure` (the PNG) and :mod:`~dexlang.handview.cli`.

Only :mod:`~dexlang.handview.cli` is imported to build the ``dex`` parser; it imports nothing
heavy (no numpy, Pinocchio or matplotlib) until the command runs.
"""

from __future__ import annotations

__all__ = ["DEFAULT_SAMPLES"]

#: About how many joint configurations are sampled per finger for its workspace.
DEFAULT_SAMPLES = 4000
