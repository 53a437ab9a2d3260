"""The browser preview of a plan (Viser): ``dex preview FILE`` and the REPL's ``:preview``.

Modules: :mod:`~dexlang.preview.plan_view` (the plan as arrays), :mod:`~dexlang.preview.meshes`
(cones, pyramids, hemispheres, hole block), :mod:`~dexlang.preview.skeleton` (links from the
Pinocchio model), :mod:`~dexlang.preview.scene` (scene nodes and their per-step update),
:mod:`~dexlang.preview.plots` (charts; the Fig. 8 panel is :mod:`dexlang.runtime.fig8`),
:mod:`~dexlang.preview.server` (server, timeline, recording) and :mod:`~dexlang.preview.cli`.

Viser is imported only when a preview starts: this package's ``__init__`` and its ``cli``
module import nothing heavy, so ``dex`` starts without it.
"""

from __future__ import annotations

from typing import Any

__all__ = ["start_preview", "PreviewServer"]


def __getattr__(name: str) -> Any:
    """Load :func:`start_preview` / :class:`PreviewServer` (and so Viser) on first use."""
    if name in __all__:
        from dexlang.preview import server

        return getattr(server, name)
    raise AttributeError(f"module 'dexlang.preview' has no attribute {name!r}")
