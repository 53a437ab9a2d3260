"""The resource limits of the dexlang front end, in one place.

Programs are checked in CI and by editors on every keystroke, some not written by the person
running them: every input must end in a result or a diagnostic, in bounded time and memory.
Each limit below is checked before the work it bounds is done, has its own diagnostic naming
the limit, and is listed in the README's "Limits" section (a test keeps the two equal).
They are far above what a hand-written program needs.
"""

from __future__ import annotations

__all__ = [
    "MAX_MAGNITUDE",
    "MIN_POSITIVE",
    "MAX_SOURCE_SIZE",
    "MAX_NESTING",
    "MAX_CALL_DEPTH",
    "MAX_MOVES",
    "MAX_ITERATIONS",
    "MAX_SAMPLES_PER_MOVE",
    "MAX_SAMPLES",
    "MAX_SPECTRUM_RUNS",
    "MAX_URDF_SIZE",
    "MAX_URDF_LINKS",
    "MAX_URDF_JOINTS",
    "MAX_PATH_LENGTH",
    "MAX_NAME_LENGTH",
]

#: The largest magnitude a value may have, in SI units (m, kg, s, rad, N, ...): no infinity arises.
MAX_MAGNITUDE = 1e12
#: The smallest value a quantity that must be positive (a length, mass, duration, speed,
#: stiffness, friction ...) may have, in SI units: below it a value is a typo or an underflow
#: (``1e-320 mm``) that would divide by zero downstream.
MIN_POSITIVE = 1e-12
#: The largest source file (bytes; characters for text given directly, e.g. in the REPL).
MAX_SOURCE_SIZE = 1_000_000
#: How deep brackets ``( [ {`` may nest (task bodies, ``repeat`` blocks, expressions).
MAX_NESTING = 64
#: How deep task calls may nest (``main`` calling ``a`` calling ``b`` ... is a depth of 3).
MAX_CALL_DEPTH = 64
#: The most moves one program may expand to.
MAX_MOVES = 200_000
#: The most ``repeat`` iterations one program may make in all (nested counts multiply).
MAX_ITERATIONS = 1_000_000
#: The most trajectory samples one move may have.
MAX_SAMPLES_PER_MOVE = 200_000
#: The most trajectory samples one program may have.
MAX_SAMPLES = 2_000_000
#: The most insertion-simulator runs one ``spectrum(..., runs N)`` may ask for.
MAX_SPECTRUM_RUNS = 10_000
#: The largest URDF file (bytes).
MAX_URDF_SIZE = 4_000_000
#: The most ``<link>`` elements a URDF hand may have (Pinocchio crashed on a 4,000-link chain).
MAX_URDF_LINKS = 256
#: The most movable (not ``fixed``) joints a URDF hand may have: Pinocchio's model data holds
#: tensors of the cube of their number (a 255-joint chain took 1.2 GB, 128 joints 0.3 GB).
MAX_URDF_JOINTS = 128
#: The longest path a program or the command line may name (characters).
MAX_PATH_LENGTH = 4096
#: The longest single file or folder name in a path (characters).
MAX_NAME_LENGTH = 255
