"""Radiance's calc language (common/calexpr.c, caldefn.c): reading .cal files.

The grammar, as calexpr.c's recursive descent has it::

    statement :  NAME ('=' | ':') E1  |  NAME '(' PARAM, ... ')' ('=' | ':') E1  |  '$' N '=' E1
    E1        :  E2 {('+' | '-') E2}               left associative
    E2        :  E3 {('*' | '/') E3}
    E3        :  E4 ['^' E3]                       right associative
    E4        :  ['-' | '+'] E5                    so -x^2 is (-x)^2, and 2^-x is 2^(-x)
    E5        :  '(' E1 ')' | NUMBER | '$' N | NAME | NAME '(' E1, ... ')'

Statements end in ``;`` (the last may not); ``{...}`` comments nest and may
stand anywhere.  Names are letters, digits, ``_``, ``.`` and the context mark
`````, starting with a letter or the mark.

Contexts (caldefn.c ``qualname``): a file is read in the context of its name
without ``.cal`` (``skybright.cal`` defines ``skybr`skybright``); rayinit.cal
is read in the global context.  A reference ``x`` made in context ``c`` finds
``x`c`` first, then the global ``x``; ``x``` is explicitly global and
```x`` explicitly local.

Expressions are kept as tuples, for the code generator:
``("num", v)``, ``("var", name)``, ``("chan", n)``, ``("call", name, [args])``,
``("neg", e)`` and ``(op, a, b)`` for op in ``+ - * / ^``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import pyparsing as pp

from .errors import RadError, RadSystemError, line_of

CNTXMARK = "`"
INITFILE = "rayinit.cal"

pp.ParserElement.enable_packrat()

class _X:
    """An expression tuple inside pyparsing's results."""

    __slots__ = ("e",)

    def __init__(self, e):
        self.e = e


def _fold_left(t):
    t = t[0]
    e = t[0].e
    for k in range(1, len(t), 2):
        e = (t[k], e, t[k + 1].e)
    return _X(e)


def _power(t):
    t = t[0]
    return _X(("^", t[0].e, t[2].e)) if len(t) == 3 else t[0]


def _unary(t):
    t = t[0]
    if len(t) == 1:
        return t[0]
    e = t[1].e
    if t[0] == "+":
        return _X(e)
    if e[0] == "num":
        return _X(("num", -e[1]))
    if e[0] == "neg":
        return _X(e[1])                      # calexpr.c getE4: no -(-E5)
    return _X(("neg", e))


_name = pp.Regex(r"[A-Za-z`][A-Za-z0-9_.`]*")
_number = pp.Regex(r"(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?").set_parse_action(lambda t: _X(("num", float(t[0]))))
_E1 = pp.Forward()
_E3 = pp.Forward()
_L, _R = pp.Suppress("("), pp.Suppress(")")
_call = (_name + _L + pp.Group(pp.DelimitedList(_E1)) + _R).set_parse_action(
    lambda t: _X(("call", t[0], [a.e for a in t[1]])))
_chan = (pp.Suppress("$") + pp.Regex(r"\d+")).set_parse_action(lambda t: _X(("chan", int(t[0]))))
_var = _name.copy().set_parse_action(lambda t: _X(("var", t[0])))
_E5 = (_L + _E1 + _R) | _number | _chan | _call | _var
_E4 = pp.Group(pp.Optional(pp.one_of("- +")) + _E5).set_parse_action(_unary)
_E3 <<= pp.Group(_E4 + pp.Optional(pp.Literal("^") + _E3)).set_parse_action(_power)
_E2 = pp.Group(_E3 + pp.ZeroOrMore(pp.one_of("* /") + _E3)).set_parse_action(_fold_left)
_E1 <<= pp.Group(_E2 + pp.ZeroOrMore(pp.one_of("+ -") + _E2)).set_parse_action(_fold_left)


_param = pp.Regex(r"[A-Za-z][A-Za-z0-9_.]*")
_defn = pp.Group(_name("name") + pp.Optional(pp.Group(_L + pp.DelimitedList(_param) + _R))("params")
                 + pp.one_of("= :")("kind") + pp.Located(_E1)("expr"))
_chandef = pp.Group(pp.Suppress("$") + pp.Regex(r"\d+")("out") + pp.Suppress("=") + pp.Located(_E1)("expr"))
_statement = _chandef | _defn
_file = pp.Optional(_statement) + pp.ZeroOrMore(pp.Suppress(";") + pp.Optional(_statement)) + pp.StringEnd()
_comment = pp.nested_expr("{", "}", content=pp.Regex(r"[^{}]+"), ignore_expr=None)
_file.ignore(_comment)
_expr_only = _E1 + pp.StringEnd()
_expr_only.ignore(_comment)


@dataclass
class Definition:
    """One definition: ``name`` qualified with its context."""

    name: str
    params: tuple[str, ...] | None       # None for a variable
    kind: str                            # "=" or ":" (a constant)
    expr: tuple
    context: str                         # the context it was read in ("" global, "`skybright")
    where: str                           # file:line


def context_of(filename: str) -> str:
    """getfunc's context for a function file: its name without .cal, non-name characters as ``_``."""
    s = filename
    if len(s) > 4 and s.lower().endswith(".cal"):
        s = s[:-4]
    s = s.lstrip(CNTXMARK)
    if not s or s == ".":
        return ""
    out = CNTXMARK + "".join(c if (c.isalnum() or c in "_.`") else "_" for c in s)
    return out.rstrip(CNTXMARK)


def qualname(name: str, context: str, lvl: int) -> str | None:
    """caldefn.c qualname: ``name`` qualified at search level ``lvl`` of ``context``, or None."""
    if name.startswith(CNTXMARK):
        if lvl > 0:
            return None
        name = name[1:]
    elif name.endswith(CNTXMARK):
        return None if lvl > 0 else name[:-1]
    ctx = context
    for _ in range(lvl):
        if not ctx:
            return None
        k = ctx.find(CNTXMARK, 1)
        ctx = ctx[k:] if k > 0 else ""
    return name + ctx


_parsed: dict[str, tuple] = {}     # expressions parsed so far (a model's thousands of texfuncs share a few)


def parse_expression(text: str, where: str = "<expression>") -> tuple:
    """One expression (a string argument of a pattern, or -e); its tree is immutable, so each text is
    parsed once."""
    got = _parsed.get(text)
    if got is not None:
        return got
    try:
        res = _expr_only.parse_string(text, parse_all=True)
    except pp.ParseBaseException as e:
        raise RadError(f"syntax error in expression \"{text}\" ({e.msg})", where) from None
    if len(_parsed) < 1 << 16:
        _parsed[text] = res[0].e
    return res[0].e


class Definitions:
    """The definitions read so far, by qualified name (later ones replace earlier ones, as dpush does)."""

    def __init__(self):
        self.defs: dict[str, Definition] = {}
        self.loaded: set[str] = set()
        self._asked: set[tuple] = set()          # the (file, path, directory, context) loads already done
        self.outputs: dict[int, tuple] = {}      # $N = E1 (rcalc's output channels)

    def parse(self, text: str, filename: str, context: str = "") -> None:
        try:
            res = _file.parse_string(text, parse_all=True)
        except pp.ParseBaseException as e:
            raise RadError(f"syntax error ({e.msg})", f"{filename}:{e.lineno}") from None
        for st in res:
            loc = st["expr"][0]
            expr = st["expr"][1][0].e
            where = f"{filename}:{line_of(text, loc)}"
            if "out" in st:
                self.outputs[int(st["out"])] = expr
                continue
            name = st["name"]
            params = tuple(st["params"][0]) if "params" in st else None
            q = qualname(name, context, 0)
            self.defs[q] = Definition(q, params, st["kind"], expr, context, where)

    def load(self, filename: str, searchpath: str | None = None, cwd: str | None = None,
             context: str | None = None) -> None:
        """loadfunc: a file found through RAYPATH, read once, in its own context."""
        from .instance import getpath, getrlibpath
        asked = (filename, searchpath, cwd, context)
        if asked in self._asked:                 # (a model's thousands of patterns name one file)
            return
        path = getpath(filename, getrlibpath() if searchpath is None else searchpath, os.R_OK, cwd=cwd)
        if path is None:
            raise RadSystemError(f'cannot find function file "{filename}"')
        key = os.path.realpath(path)
        self._asked.add(asked)
        if key in self.loaded:
            return
        self.loaded.add(key)
        with open(path, encoding="latin-1") as f:
            text = f.read()
        self.parse(text, filename, context_of(filename) if context is None else context)

    def lookup(self, name: str, context: str) -> Definition | None:
        """varlookup: the most qualified definition of ``name`` seen from ``context``."""
        lvl = 0
        while True:
            q = qualname(name, context, lvl)
            if q is None:
                return None
            d = self.defs.get(q)
            if d is not None:
                return d
            lvl += 1


# rt/func.c initfunc: the ray channels, defined before rayinit.cal
RAY_CHANNELS = {"Dx": 1, "Dy": 2, "Dz": 3, "Nx": 4, "Ny": 5, "Nz": 6, "Px": 7, "Py": 8, "Pz": 9, "T": 10,
                "Rdot": 11, "S": 12, "Tx": 13, "Ty": 14, "Tz": 15, "Ix": 16, "Iy": 17, "Iz": 18, "Jx": 19,
                "Jy": 20, "Jz": 21, "Kx": 22, "Ky": 23, "Kz": 24, "Ts": 25, "Lu": 26, "Lv": 27}
# what m_brdf.c setbrdfunc sets for BRTDfunc's expressions: the perturbed normal, its dot product and the
# material's colour (its patterns), given here as further channels
BRTD_CHANNELS = {"NxP": 28, "NyP": 29, "NzP": 30, "RdotP": 31, "CrP": 32, "CgP": 33, "CbP": 34}
# what m_direct.c redirect sets for prism1's and prism2's expressions: the direction to the light source a
# shadow ray is relayed toward, in function space (0 for other rays); the channels a directional function's
# light direction is given in
PRISM_CHANNELS = {"DxA": 35, "DyA": 36, "DzA": 37}


def ray_definitions(searchpath: str | None = None) -> Definitions:
    """What rtrace has before any pattern's file: the ray channels and rayinit.cal."""
    d = Definitions()
    for name, n in RAY_CHANNELS.items():
        d.defs[name] = Definition(name, None, "=", ("chan", n), "", "rt/func.c")
    for name, n in BRTD_CHANNELS.items():
        d.defs[name] = Definition(name, None, "=", ("chan", n), "", "rt/m_brdf.c")
    for name, n in PRISM_CHANNELS.items():
        d.defs[name] = Definition(name, None, "=", ("chan", n), "", "rt/m_direct.c")
    d.load(INITFILE, searchpath, context="")
    return d
