"""``python -m dexlang``: the ``dex`` command line."""

from dexlang.cli import entry

if __name__ == "__main__":
    entry()
