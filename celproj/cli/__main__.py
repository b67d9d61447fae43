import sys

from . import main

# Guarded: Dask's worker processes (--scheduler local) start by spawning, which imports the
# main module of ``python -m celproj.cli`` again under another name.
if __name__ == "__main__":
    sys.exit(main())
