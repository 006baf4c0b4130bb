"""Errors raised while reading Radiance input.

Every reader in radparse raises :class:`RadError` for bad input.  Its text
names where the problem is (``file:line`` or ``file:byte N``) and what it is,
so that the command line can print it as rpict does::

    rpict-gpu: fatal - scene.rad:12: undefined modifier "red"
"""

from __future__ import annotations


class RadError(Exception):
    """Bad Radiance input: a message, and where it was found.  ``severity`` is rpict's error class:
    "fatal" (a USER error, exit status 1) or "system" (a SYSTEM error, exit status 2: a file that cannot
    be found or opened)."""

    severity = "fatal"

    def __init__(self, message: str, where: str | None = None):
        self.message = message
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)

    def again(self, message: str, where: str | None = None) -> "RadError":
        """The same kind of error with another message or place (one that names what it was met in)."""
        return type(self)(message, where)


class RadSystemError(RadError):
    """A file that cannot be found or opened (Radiance's error(SYSTEM, ...))."""

    severity = "system"


def line_of(data: bytes | str, offset: int) -> int:
    """1-based line number of byte (or character) ``offset`` in ``data``."""
    nl = b"\n" if isinstance(data, (bytes, bytearray, memoryview)) else "\n"
    return data.count(nl, 0, offset) + 1


def say(line: str) -> None:
    """One line on stderr, its bytes as read: names and words from files that are not UTF-8 (kept as
    surrogate escapes) go out as the bytes they were, as Radiance prints them."""
    import sys

    data = (line + "\n").encode("utf-8", "surrogateescape")
    sys.stderr.flush()
    buffer = getattr(sys.stderr, "buffer", None)
    if buffer is None:
        sys.stderr.write(data.decode("utf-8", "replace"))
        return
    buffer.write(data)
    buffer.flush()


def warn(message: str) -> None:
    """Print a warning in rpict's style on stderr."""
    say(f"rpict-gpu: warning - {message}")
