"""A progress bar for the long commands: on stderr when it is a terminal, nothing when it is not
(piped, redirected, a test), so that scripts read the commands' output as it always was."""
from __future__ import annotations

import sys

from tqdm import tqdm


class TerminalProgress:
    """`with TerminalProgress("search", "steps") as progress:` then `progress(done, total)` as the
    work goes on; the bar disappears when the block ends, leaving the command's own output."""

    def __init__(self, description: str, unit: str, total: float | None = None):
        # disable=None: tqdm shows the bar only when its stream (stderr) is a terminal
        self._bar = tqdm(total=total, desc=description, unit=f" {unit}", disable=None, leave=False,
                         dynamic_ncols=True)

    @property
    def shown(self) -> bool:
        return not self._bar.disable

    def __call__(self, done: float, total: float | None = None) -> None:
        new_total = total is not None and total != self._bar.total
        if new_total:
            self._bar.total = total
        self._bar.update(done - self._bar.n)
        if new_total and self.shown:  # the whole at once, not after tqdm's next interval
            self._bar.refresh()

    def write(self, text: str) -> None:
        """A line on stderr, above the bar while there is one."""
        if self.shown:
            self._bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def __enter__(self) -> TerminalProgress:
        return self

    def __exit__(self, *_exc: object) -> None:
        self._bar.close()
