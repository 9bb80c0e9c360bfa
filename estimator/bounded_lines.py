"""A text file's lines read in blocks of bounded size, whatever the file holds.

A sparse or truncated file (NUL bytes), a file that is not text, or a line with no end (a
50 MB line, a file whose line breaks were lost) is refused at the block that holds it, with
the byte or row where it starts: no line is ever read whole before it is known to be short,
so the memory a reader needs is its block's, never the file's. A UTF-8 byte order mark
(as spreadsheet programs write) is skipped.
"""
from __future__ import annotations

from typing import BinaryIO

from .errors import InputError

MAX_LINE_BYTES = 1 << 16  # a run's row is some 70 bytes and its header under a kilobyte
CHUNK_BYTES = 1 << 22     # read at a time; a block holds its rows' chunks, at most MAX_BLOCK_BYTES more
MAX_BLOCK_BYTES = 1 << 24  # of lines in one block, however long they are: 100 000 rows of a run take 7 MB
UTF8_BOM = b"\xef\xbb\xbf"


class BoundedLines:
    """`read(count)`: the next count lines (fewer at the end of the file, or where count lines
    of that length would pass MAX_BLOCK_BYTES) as text without their line ends.

    name: the file as messages name it; error: the InputError class they raise."""

    def __init__(self, src: BinaryIO, name: str, error: type[InputError]) -> None:
        self.src, self.name, self.error = src, name, error
        self.next_row = 1  # the file's row number of the next line returned
        self._lines: list[str] = []  # read, not yet returned
        self._tail = b""  # a line whose end is not read yet
        self._tail_at = len(UTF8_BOM)  # its byte offset in the file
        if src.read(len(UTF8_BOM)) != UTF8_BOM:
            self._tail_at = src.seek(0)
        self._ended = False

    def read(self, count: int) -> list[str]:
        size = sum(map(len, self._lines))
        while len(self._lines) < count and size <= MAX_BLOCK_BYTES and not self._ended:
            size += self._read_chunk()
        block, self._lines = self._lines[:count], self._lines[count:]
        self.next_row += len(block)
        return block

    def _read_chunk(self) -> int:
        """Reads a chunk and keeps the lines it ends; returns their bytes."""
        chunk = self.src.read(CHUNK_BYTES)
        self._ended = not chunk
        raw = self._tail + chunk
        cut = len(raw) if self._ended else raw.rfind(b"\n") + 1
        at, self._tail, self._tail_at = self._tail_at, raw[cut:], self._tail_at + cut
        first_row = self.next_row + len(self._lines)
        if len(self._tail) > MAX_LINE_BYTES:
            self._refuse_nul(raw, at)  # the likelier story of a line without end
            self._too_long(first_row + raw.count(b"\n", 0, cut))
        complete = raw[:cut]
        nul = complete.find(b"\0")
        try:
            lines = complete.decode("utf-8").split("\n")
        except UnicodeDecodeError as exc:
            if 0 <= nul < exc.start:
                self._refuse_nul(complete, at)
            raise self.error(f"{self.name}: not a text file: byte {at + exc.start} is not UTF-8") from None
        if nul >= 0:
            self._refuse_nul(complete, at)
        if lines[-1] == "":  # the last line's end, or no line at all
            lines.pop()
        if max(map(len, lines), default=0) > MAX_LINE_BYTES:
            self._too_long(first_row + next(k for k, line in enumerate(lines) if len(line) > MAX_LINE_BYTES))
        self._lines += lines
        return cut

    def _refuse_nul(self, raw: bytes, at: int) -> None:
        nul = raw.find(b"\0")
        if nul >= 0:
            raise self.error(f"{self.name}: the file holds NUL bytes from byte {at + nul}: truncated or sparse?")

    def _too_long(self, row: int) -> None:
        raise self.error(f"{self.name}: row {row} is longer than {MAX_LINE_BYTES} bytes: not a row of this "
                         "format (are its line breaks missing?)")
