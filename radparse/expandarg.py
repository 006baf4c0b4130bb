"""Radiance's command-line argument expansion (common/expandarg.c).

An argument ``@file`` is replaced by the words of that file and ``$VAR`` by
the words of an environment variable, as rpict does it.  What the real
Radiance 6.0a binaries do, and so what this module does:

* words are split at C white space (space, tab, newline, CR, VT, FF);
  quotes are *not* special (``-ab "3"`` gives the word ``"3"``);
* ``@file`` is opened as given, relative to the current directory (RAYPATH
  is not searched); a missing or unreadable file is an error
  ("cannot expand '@file'");
* an undefined ``$VAR`` is an error too; a variable that is set but empty
  expands to no words;
* the words that an expansion produces are expanded again if they start with
  ``@`` or ``$`` (rpict loops on expandarg at the same position).

rpict expands only the words it reaches as options (and the first
non-option, the octree); :func:`expand_args` expands every word, and
:func:`expandarg` expands one position, for a caller that wants rpict's loop
exactly.
"""

from __future__ import annotations

import os

from .errors import RadError
from .words import CSPACE, wordstring

__all__ = ["expand_args", "expandarg", "wordstring"]

ENVEXPCHR = "$"
FILEXPCHR = "@"
MAXDEPTH = 64  # Radiance loops for ever on a file that names itself

_CSPACE = CSPACE


def _expand_one(word: str) -> list[str] | None:
    """The words for one argument, or None if it is a regular argument."""
    if word.startswith(FILEXPCHR):
        fname = word[1:]
        if not fname:
            raise RadError(f"cannot expand '{word}': no file name")
        try:
            with open(fname, "rb") as fp:
                data = fp.read()
        except OSError as e:
            raise RadError(f"cannot expand '{word}': {e.strerror or e}") from None
        return wordstring(data.decode("utf-8", errors="surrogateescape"))
    if word.startswith(ENVEXPCHR):
        name = word[1:]
        val = os.environ.get(name) if name else None
        if val is None:
            raise RadError(f"cannot expand '{word}': environment variable {name!r} is not set")
        return wordstring(val)
    return None


def expandarg(argv: list[str], n: int) -> tuple[list[str], bool]:
    """expandarg.c expandarg: expand the argument at position ``n`` once.

    Returns (new list, True) if ``argv[n]`` was ``@file`` or ``$VAR``, else
    (argv, False).  Raises RadError where Radiance fails ("cannot expand").
    """
    if n >= len(argv):
        return argv, False
    words = _expand_one(argv[n])
    if words is None:
        return argv, False
    return list(argv[:n]) + words + list(argv[n + 1:]), True


def expand_args(argv: list[str]) -> list[str]:
    """Expand every ``@file`` and ``$VAR`` word of ``argv`` (see module doc).

    Words that an expansion produces are expanded in their turn; a chain
    deeper than MAXDEPTH (a file that includes itself) raises RadError.
    """
    return _expand_list(list(argv), 0)


def _expand_list(words: list[str], depth: int) -> list[str]:
    out: list[str] = []
    for w in words:
        sub = _expand_one(w)
        if sub is None:
            out.append(w)
            continue
        if depth >= MAXDEPTH:
            raise RadError(f"cannot expand '{w}': expansion nested too deeply")
        out.extend(_expand_list(sub, depth + 1))
    return out
