"""The grasp search's defaults, importable without numerics (the command line's registrar)."""

__all__ = ["DEFAULT_CANDIDATES", "DEFAULT_TOP"]

#: Candidates sampled by ``dex grasps`` and by ``dex run`` on a program with an open grasp.
DEFAULT_CANDIDATES = 256
#: Candidates planned in full and ranked.
DEFAULT_TOP = 5
