"""``python -m dexlang``: the ``dex`` command line."""

import sys

from dexlang.cli import main

if __name__ == "__main__":
    sys.exit(main())
