"""`python -m triadcal` is the `triadcal` command."""
import sys

from triadcal.app.cli import main

sys.exit(main())
