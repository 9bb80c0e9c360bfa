"""The one base class of "the input is wrong": a file, a setting or an option that the user can
correct. Its message names what is wrong (the file, the row, the key) and what would be right; the
command line prints it as one line with exit status 2, and the window shows it in one line, each
catching this class once instead of every kind of error by name."""
from __future__ import annotations


class InputError(ValueError):
    """Bad input, told in words that say what to change (a ValueError, so older callers still catch it)."""
