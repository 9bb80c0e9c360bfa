"""`python -m triadcal` is the `triadcal` command."""
import sys

from triadcal.app.cli import main

# Guarded: a process spawned for a session's modules (multiprocessing "spawn") imports this module again.
if __name__ == "__main__":
    sys.exit(main())
