"""Stored text as the terminal may show it: a serial or operator name from a file or another
station is data, and its control characters (terminal escapes, bidi overrides) are shown escaped."""


def shown(text: str) -> str:
    """`text` with every character Python's repr would escape written as its escape (ESC as \\x1b)."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)
