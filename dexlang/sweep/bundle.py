"""Program bundles: the unit of work a sweep sends to its workers, and the workers' cache.

A :class:`Bundle` holds the source files of a program -- the main file, every file it
imports and every URDF file its hand loads (the standard library is part of the installed
dexlang and is not copied) -- keyed by their path relative to the files' common folder,
with a SHA-256 content hash.  A worker on another machine therefore needs no shared file
system: :func:`prepared` writes the files into a folder named by the hash under the
system's temporary folder (once per machine; files are replaced atomically, so worker
processes of one machine may do it at the same time) and keeps, per bundle hash and worker
process, a :class:`Prepared` program: the parsed modules and, per hand definition, the
Pinocchio :class:`~dexlang.kinematics.HandModel`.  Each point then only applies its
overrides, checks and compiles (:mod:`dexlang.sweep.overrides`) and plans.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
import threading
from collections import OrderedDict
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from msgspec import Struct

from dexlang.errors import SourceError, SourceErrors, SourceSpan
from dexlang.semantics.checker import Analysis, analyse
from dexlang.semantics.modules import LoadedProgram, display_name, load_program
from dexlang.semantics.units import Quantity
from dexlang.sweep.overrides import Sweepable, override_modules, sweepables

__all__ = ["Bundle", "Prepared", "make_bundle", "prepared", "CACHE_SIZE", "cache_info"]

#: How many prepared bundles a worker process keeps (least recently used go first).
CACHE_SIZE = 8

_CACHE: OrderedDict[str, Prepared] = OrderedDict()
_LOCK = threading.Lock()
_STATS = {"prepared": 0, "reused": 0}


class Bundle(Struct, frozen=True):
    """A program's source files. ``main`` is the main file's key in ``files`` (relative,
    ``/``-separated); ``origin`` the main file as the user named it and ``origin_dir`` the
    files' common folder as seen there (both for messages and the plans' ``program``)."""

    main: str
    files: tuple[tuple[str, bytes], ...]
    digest: str
    origin: str
    origin_dir: str

    @property
    def size(self) -> int:
        """Bytes of source held."""
        return sum(len(data) for _, data in self.files)


def _program_files(loaded: LoadedProgram, analysis: Analysis) -> list[Path]:
    from dexlang.resources import stdlib_dir

    stdlib = stdlib_dir().resolve()
    paths = [Path(m.file).resolve() for m in loaded.modules]
    paths += [Path(h.urdf) for h in analysis.defs.hands.values() if h.urdf is not None]
    return sorted({p for p in paths if not p.is_relative_to(stdlib)})


def _digest(main: str, files: tuple[tuple[str, bytes], ...]) -> str:
    h = hashlib.sha256(main.encode())
    for name, data in files:
        h.update(b"\0" + name.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


def make_bundle(path: Path, program: Prepared) -> Bundle:
    """The bundle of the program at ``path`` (already loaded and checked as ``program``)."""
    main = path.resolve()
    paths = _program_files(program.loaded, program.analysis)
    root = Path(os.path.commonpath([p.parent for p in paths]))
    files = tuple((p.relative_to(root).as_posix(), p.read_bytes()) for p in paths)
    key = main.relative_to(root).as_posix()
    return Bundle(key, files, _digest(key, files), str(path), display_name(root))


def _write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.is_file() and path.read_bytes() == data:
        return
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".part-")
    with os.fdopen(fd, "wb") as out:
        out.write(data)
    os.replace(tmp, path)


def _materialise(bundle: Bundle) -> Path:
    root = Path(tempfile.gettempdir()) / f"dexlang-sweep-{os.getuid()}" / bundle.digest
    root.mkdir(parents=True, exist_ok=True, mode=0o700)
    for name, data in bundle.files:
        _write(root / name, data)
    return root


def _prefix(folder: str) -> str:
    return "" if folder in ("", ".") else folder.rstrip(os.sep) + os.sep


class Prepared:
    """A program parsed and checked once, ready to be compiled with overrides at many points.

    On a worker the files are read from a copy under ``copy_root``; :meth:`tidy` then names
    them in messages as the user's files under ``origin_dir``."""

    def __init__(self, main: Path, *, copy_root: Path | None = None, origin_dir: str = "") -> None:
        self.loaded = load_program(main)
        self.analysis = analyse(
            self.loaded.modules, self.loaded.errors, main=self.loaded.main, compile_mode=False
        )
        self.analysis.raise_errors()
        if not self.analysis.defs.runs:
            raise SourceErrors(
                [
                    SourceError(
                        "this file has no 'run': it is a library, there is nothing to sweep",
                        SourceSpan(self.loaded.main.file, 1, 1),
                        hint="add e.g. 'run main()' at the end",
                    )
                ]
            )
        self.table: dict[str, Sweepable] = sweepables(self.analysis)
        self._copy_prefix = _prefix(display_name(copy_root)) if copy_root is not None else ""
        self._origin_prefix = _prefix(origin_dir)
        self._hands: dict[str, Any] = {}

    def compile(self, values: Mapping[str, Quantity]) -> Any:
        """The :class:`~dexlang.compiled.ir.Program` with ``values`` set (SourceErrors if the
        program does not check with them)."""
        from dexlang.compiler import compile_checked

        modules = override_modules(self.loaded.modules, self.table, values)
        analysis = analyse(modules, [], main=modules[-1], compile_mode=True)
        analysis.raise_errors()
        assert analysis.program is not None
        return compile_checked(analysis.program, analysis.sources)

    def hand_model(self, program: Any) -> Any:
        """The :class:`~dexlang.kinematics.HandModel` of ``program.hand``, built once per hand
        definition (a sweep over a link length builds one per length)."""
        from dexlang.kinematics import HandModel

        key = hashlib.sha256(pickle.dumps(program.hand)).hexdigest()
        model = self._hands.get(key)
        if model is None:
            model = self._hands[key] = HandModel.from_def(program.hand, Path(program.file).parent)
        return model

    def tidy(self, text: str) -> str:
        """``text`` with the worker's copy of the files named as the user's files."""
        return text.replace(self._copy_prefix, self._origin_prefix) if self._copy_prefix else text


def prepared(bundle: Bundle) -> Prepared:
    """This process's :class:`Prepared` program of ``bundle`` (written out and parsed on
    first use, then reused for every point of every chunk of the bundle)."""
    key = f"{bundle.digest}:{bundle.origin_dir}"  # messages name the driver's folder
    with _LOCK:
        hit = _CACHE.get(key)
        if hit is not None:
            _CACHE.move_to_end(key)
            _STATS["reused"] += 1
            return hit
        root = _materialise(bundle)
        program = Prepared(root / bundle.main, copy_root=root, origin_dir=bundle.origin_dir)
        _CACHE[key] = program
        _STATS["prepared"] += 1
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
        return program


def cache_info() -> dict[str, int]:
    """How often this process prepared a bundle and how often it reused one."""
    return dict(_STATS)
