"""The commands' own input error: an option or an argument that is wrong, said in one line."""
from __future__ import annotations

from triadcal.estimator.errors import InputError


class CliError(InputError):
    """A user error with a message that says what to change."""
