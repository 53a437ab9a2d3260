"""Which hands ``dex show hand TARGET`` shows: a stdlib hand by name, or the hands of a file.

``TARGET`` is a file when it names an existing file or ends in ``.dex``; otherwise it is the
dotted name of a stdlib hand module, with or without the leading ``hands.`` (``karlsruhe``,
``urdf.four_finger``, ``hands.karlsruhe``).  A file shows every hand in its scope: the hands it
defines and the hands it imports (a program that says ``use hands.karlsruhe`` shows that hand),
in the order the checker resolved them.
"""

from __future__ import annotations

from pathlib import Path

from dexlang.compiled.ir import HandDef
from dexlang.errors import UsageError
from dexlang.resources import stdlib_dir
from dexlang.semantics import check_path
from dexlang.semantics.evaluate import did_you_mean
from dexlang.semantics.modules import display_name, stdlib_modules

__all__ = ["stdlib_hand_names", "resolve_target", "load_hands"]

_HANDS = "hands"


def stdlib_hand_names() -> list[str]:
    """The stdlib hand modules as ``dex show hand`` names them (``karlsruhe``, ``urdf.four_finger``)."""
    prefix = f"{_HANDS}."
    return [m[len(prefix) :] for m in stdlib_modules() if m.startswith(prefix)]


def resolve_target(target: str) -> Path:
    """The ``.dex`` file that ``target`` (a stdlib hand name or a file) stands for."""
    path = Path(target)
    if path.is_file():
        return path
    if target.endswith(".dex"):
        raise UsageError(f"no such file: {target}")
    name = target.removeprefix(f"{_HANDS}.")
    names = stdlib_hand_names()
    if name not in names:
        hint = did_you_mean(name, names) or f"stdlib hands: {', '.join(names)}"
        raise UsageError(f"no stdlib hand '{target}' and no such file ({hint})")
    return stdlib_dir().joinpath(_HANDS, *name.split(".")).with_suffix(".dex")


def load_hands(target: str) -> tuple[Path, list[HandDef]]:
    """The file of ``target`` and the hands in its scope (its errors are raised as SourceErrors)."""
    path = resolve_target(target)
    analysis = check_path(path, compile_mode=False)
    analysis.raise_errors()
    hands = list(analysis.defs.hands.values())
    if not hands:
        raise UsageError(
            f"{display_name(path.resolve())} defines no hand and imports none "
            f"(stdlib hands: {', '.join(stdlib_hand_names())})"
        )
    return path, hands
