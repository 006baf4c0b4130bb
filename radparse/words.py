"""Radiance's word and number tests (common/words.c, badarg.c) and C's atoi
and atof, shared by the view, option, transform and argument readers.

These follow C in the "C" locale: white space is C's isspace(), digits are
ASCII only, ``iskip``/``fskip`` return the index after a number (or None),
and badarg's ``isintd``/``isfltd`` accept a number followed by the end or
one of " \\t\\r\\n".
"""

from __future__ import annotations

import re

CSPACE = " \t\n\v\f\r"          # isspace() in the "C" locale
DELIM = " \t\r\n"               # badarg's delimiter set


def _isdigit(s: str, i: int) -> bool:
    return i < len(s) and "0" <= s[i] <= "9"


def iskip(s: str, i: int = 0) -> int | None:
    """words.c iskip: the index after an integer starting at s[i], or None."""
    n = len(s)
    while i < n and s[i] in CSPACE:
        i += 1
    if i < n and s[i] in "+-":
        i += 1
    if not _isdigit(s, i):
        return None
    while _isdigit(s, i):
        i += 1
    return i


def fskip(s: str, i: int = 0) -> int | None:
    """words.c fskip: the index after a float starting at s[i], or None."""
    n = len(s)
    while i < n and s[i] in CSPACE:
        i += 1
    if i < n and s[i] in "+-":
        i += 1
    start = cp = i
    while _isdigit(s, cp):
        cp += 1
    if cp < n and s[cp] == ".":
        cp += 1
        start += 1
        while _isdigit(s, cp):
            cp += 1
    if cp == start:
        return None
    if cp < n and s[cp] in "eE":
        cp += 1
        if cp < n and s[cp] in CSPACE:
            return None
        return iskip(s, cp)
    return cp


def isint(s: str) -> bool:
    e = iskip(s)
    return e is not None and e == len(s)


def isflt(s: str) -> bool:
    e = fskip(s)
    return e is not None and e == len(s)


def isintd(s: str, delim: str = DELIM) -> bool:
    e = iskip(s)
    return e is not None and (e == len(s) or s[e] in delim)


def isfltd(s: str, delim: str = DELIM) -> bool:
    e = fskip(s)
    return e is not None and (e == len(s) or s[e] in delim)


def isprint(c: str) -> bool:
    """isprint() in the "C" locale: ASCII 0x20..0x7e only."""
    return " " <= c <= "~"


def atoi(s: str) -> int:
    """C atoi as glibc does it: (int)strtol(s), i.e. clamp to 64 bits, then
    keep the low 32 bits (two's complement)."""
    e = iskip(s)
    if e is None:
        return 0
    v = int(s[:e].strip(CSPACE))
    v = max(-(1 << 63), min((1 << 63) - 1, v))
    v &= 0xFFFFFFFF
    return v - (1 << 32) if v >= (1 << 31) else v


_ATOF = re.compile(r"[ \t\n\v\f\r]*([-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)")


def atof(s: str) -> float:
    """C atof: the longest leading decimal number (0 if none), so "1e" is 1."""
    m = _ATOF.match(s)
    return float(m.group(1)) if m else 0.0


def wordstring(text: str) -> list[str]:
    """Split on C isspace() characters only (Python's split() knows more)."""
    out: list[str] = []
    cur: list[str] = []
    for ch in text:
        if ch in CSPACE:
            if cur:
                out.append("".join(cur))
                cur = []
        else:
            cur.append(ch)
    if cur:
        out.append("".join(cur))
    return out
