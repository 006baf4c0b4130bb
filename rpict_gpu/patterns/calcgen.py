"""The calc language compiled to Warp: definitions inlined into one graph, then Python source of a ``@wp.func``.

``CalcCompiler.compile`` evaluates an expression symbolically, the way
calcomp's evaluator would at run time, but once, ahead of time:

- every user function is inlined with its arguments bound by name (a
  parameter may name a function, as rayinit.cal's ``dot(v1, v2)`` expects);
- constants fold in double precision (``PI``, ``DEGREE``, ``if`` and
  ``select`` with a constant first argument choose their branch here, so a
  recursion like rayinit.cal's ``turbulence`` unrolls until its test folds);
- a recursion whose depth only the ray's values decide (its call inside an
  ``if`` or ``select`` that does not fold, as Radiance's weave.cal has) is
  unrolled RECURSION_LIMIT calls deep, or for a function that calls itself
  in f places, log_f(UNROLLED_COPIES) deep (each level multiplies the copies,
  and with them NVRTC's time); a call deeper still is an "overflow" node,
  which counts itself at run time (the emitter's inputs say how) so that the
  caller reports it instead of a wrong value;
- equal sub-expressions are one node (hash-consing), computed once.

The graph's inputs are the ray channels ($1 .. $27, rt/func.c ``chanvalue``)
and the pattern's real arguments (``arg(n)``); what is left is emitted by
``emit_function`` as straight-line Warp code, ``if`` and ``select`` as real
branches so only the chosen side is computed, as calcomp evaluates lazily.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from radparse.calc import Definition, Definitions
from radparse.errors import RadError

MAXDEPTH = 64                  # inlining depth: deeper is a recursion that never folds
RECURSION_LIMIT = 16           # nested calls of a function that calls itself once, under branches decided at
UNROLLED_COPIES = 16           # run time; one that calls itself f times: at most this many copies of its body

# calfunc.c's library and rt/func.c's funset (argument counts; None: any, at least one)
UNARY = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin, "acos": math.acos,
         "atan": math.atan, "exp": math.exp, "log": math.log, "log10": math.log10, "sqrt": math.sqrt,
         "floor": math.floor, "ceil": math.ceil, "erf": math.erf, "erfc": math.erfc}
RAY_FUNCS = {"source_theta": 1, "source_phi": 1, "source_corr": 2}
NOISE = ("noise3", "noise3x", "noise3y", "noise3z", "fnoise3")
LIBRARY = set(UNARY) | {"atan2", "min", "max", "if", "select", "rand", "arg"} | set(RAY_FUNCS) | set(NOISE)


def cal_rand(x: float) -> float:
    """calfunc.c l_rand."""
    x *= 1.0 / (1.0 + x * x) + 2.71828182845904
    x += .785398163397447 - math.floor(x)
    x = 1e5 / x
    return x - math.floor(x)


@dataclass(frozen=True, eq=False)
class Node:
    op: str
    args: tuple = ()
    val: object = None

    @property
    def const(self) -> bool:
        return self.op == "const"


def _fold(op: str, vals: list[float]) -> float | None:
    try:
        if op == "+":
            return vals[0] + vals[1]
        if op == "-":
            return vals[0] - vals[1]
        if op == "*":
            return vals[0] * vals[1]
        if op == "/":
            return vals[0] / vals[1]
        if op == "^":
            r = math.pow(vals[0], vals[1])
            return r if math.isfinite(r) else None
        if op == "neg":
            return -vals[0]
        if op in UNARY:
            return float(UNARY[op](vals[0]))
        if op == "atan2":
            return math.atan2(vals[0], vals[1])
        if op == "min":
            return min(vals)
        if op == "max":
            return max(vals)
        if op == "rand":
            return cal_rand(vals[0])
    except (ValueError, ZeroDivisionError, OverflowError):
        return None                      # left to run time (a domain error skips the pattern, as errno does)
    return None


@dataclass
class _Scope:
    context: str
    params: dict = field(default_factory=dict)     # name -> _Thunk
    depth: int = 0
    branch: bool = False                           # inside an if or select decided at run time
    runtime: tuple = ()                            # the functions entered from such branches, outermost first


@dataclass
class _Thunk:
    expr: tuple
    scope: _Scope
    where: str


class CalcCompiler:
    """Expressions of ``defs`` as graphs of ``Node`` (input channel $n is a "chan" node; what it reads is
    the emitter's ``inputs``)."""

    def __init__(self, defs: Definitions):
        self.defs = defs
        self._nodes: dict = {}
        self._vars: dict[str, Node] = {}
        self._busy: set[str] = set()
        self._calls: dict = {}
        self.overflows: dict[str, tuple] = {}        # functions cut: name -> (where defined, calls deep)
        self._limits: dict[str, int] = {}

    # nodes, hash-consed and folded
    def node(self, op: str, *args: Node, val=None) -> Node:
        if op not in ("if", "select", "const", "chan", "arg", "nargs", "data") and args and \
                all(a.const for a in args):
            v = _fold(op, [a.val for a in args])
            if v is not None:
                return self.const(v)
        if op == "*":
            a, b = args
            for x, y in ((a, b), (b, a)):
                if x.const and x.val == 1.0:
                    return y
                if x.const and x.val == 0.0:
                    return x                     # calexpr.c: (E * 0) is 0
        if op == "+":
            a, b = args
            if a.const and a.val == 0.0:
                return b
            if b.const and b.val == 0.0:
                return a
        if op == "-" and args[1].const and args[1].val == 0.0:
            return args[0]
        if op == "/" and args[1].const and args[1].val == 1.0:
            return args[0]
        if op == "^" and args[1].const and args[1].val == 1.0:
            return args[0]
        if op == "^" and args[1].const and args[1].val == 0.0:
            return self.const(1.0)
        if op == "neg" and args[0].op == "neg":
            return args[0].args[0]
        key = (op, tuple(id(a) for a in args), val)
        n = self._nodes.get(key)
        if n is None:
            n = Node(op, args, val)
            self._nodes[key] = n                     # (kept, so its children and their ids stay alive)
        return n

    def const(self, v: float) -> Node:
        key = ("const", (), float(v))
        n = self._nodes.get(key)
        if n is None:
            n = Node("const", (), float(v))
            self._nodes[key] = n
        return n

    # evaluation
    def compile(self, expr: tuple, context: str = "", where: str = "") -> Node:
        import sys
        old = sys.getrecursionlimit()
        sys.setrecursionlimit(max(old, 20000))   # inlining recurses in Python as deep as the calc code nests
        try:
            return self._value(expr, _Scope(context), where)
        finally:
            sys.setrecursionlimit(old)

    def _value(self, e: tuple, sc: _Scope, where: str) -> Node:
        op = e[0]
        if op == "num":
            return self.const(e[1])
        if op == "node":                 # an argument already evaluated
            return e[1]
        if op == "missing":
            raise RadError(f'too few arguments to "{e[2]}" (no "{e[1]}")', where or None)
        if op == "chan":
            return self.node("chan", val=e[1])
        if op == "var":
            return self._var(e[1], sc, where)
        if op == "neg":
            return self.node("neg", self._value(e[1], sc, where))
        if op == "call":
            return self._call(e[1], e[2], sc, where)
        return self.node(op, self._value(e[1], sc, where), self._value(e[2], sc, where))

    def _var(self, name: str, sc: _Scope, where: str) -> Node:
        th = sc.params.get(name)
        if th is not None:
            return self._value(th.expr, th.scope, th.where)
        d = self.defs.lookup(name, sc.context)
        if d is None:
            if name in LIBRARY:
                raise RadError(f'function "{name}" used as a variable', where or None)
            raise RadError(f'undefined variable "{name}"', where or None)
        if d.params is not None:
            raise RadError(f'function "{name}" used as a variable', where or d.where)
        got = self._vars.get(d.name)
        if got is not None:
            return got
        if d.name in self._busy:
            raise RadError(f'recursive definition of "{name}"', d.where)
        self._busy.add(d.name)
        try:
            v = self._value(d.expr, _Scope(d.context, {}, sc.depth + 1), d.where)
        finally:
            self._busy.discard(d.name)
        self._vars[d.name] = v
        return v

    def call(self, name: str, args: list[Node], context: str = "", where: str = "") -> Node:
        """funvalue: the function ``name`` (seen from ``context``) of argument nodes."""
        return self._call(name, [("node", a) for a in args], _Scope(context), where)

    def funvalue(self, name: str, args: list[Node], context: str = "", where: str = "") -> Node:
        """calcomp's funvalue: the function ``name`` (user-defined or of the library) of argument nodes; a
        variable of that name is no function (libfunc's error)."""
        d = self.defs.lookup(name, context)
        if (d is None or d.params is None) and name not in LIBRARY:
            raise RadError(f"{name}(): undefined function", where or None)
        return self.call(name, args, context, where)

    def nparams(self, name: str, context: str = "") -> int:
        """fundefined: how many parameters the function ``name`` takes."""
        d = self.defs.lookup(name, context)
        if d is not None and d.params is not None:
            return len(d.params)
        return {"atan2": 2, "if": 3}.get(name, 1)

    def _function(self, name: str, sc: _Scope, where: str):
        """What ``name(...)`` calls from scope ``sc``: a Definition, a library name (str)."""
        for _ in range(MAXDEPTH):
            th = sc.params.get(name)
            if th is None:
                break
            if th.expr[0] != "var":
                raise RadError(f'argument "{name}" is not a function', where or None)
            name, sc = th.expr[1], th.scope
        d = self.defs.lookup(name, sc.context)
        if d is not None and d.params is not None:
            return d
        if name in LIBRARY:
            return name
        if d is not None:
            raise RadError(f'variable "{name}" called as a function', where or d.where)
        raise RadError(f'undefined function "{name}"', where or None)

    def _call(self, name: str, args: list, sc: _Scope, where: str) -> Node:
        fn = self._function(name, sc, where)
        if isinstance(fn, Definition):
            return self._user_call(fn, args, sc, where)
        return self._library_call(fn, args, sc, where)

    def _arg_key(self, a: tuple, sc: _Scope, where: str):
        """An argument: a node, or a function (name passed to a parameter used as one)."""
        if a[0] == "var" and a[1] not in sc.params:
            d = self.defs.lookup(a[1], sc.context)
            if (d is not None and d.params is not None) or (d is None and a[1] in LIBRARY):
                return ("fn", a[1], sc.context)
        elif a[0] == "var":
            th = sc.params[a[1]]
            return self._arg_key(th.expr, th.scope, th.where)
        return self._value(a, sc, where)

    def _user_call(self, d: Definition, args: list, sc: _Scope, where: str) -> Node:
        runtime = sc.runtime + ((d.name,) if sc.branch else ())
        if sc.branch and runtime.count(d.name) > self._limit(d):
            self.overflows.setdefault(d.name, (d.where or "", self._limit(d)))
            return self.node("overflow", val=d.name)
        if sc.depth > MAXDEPTH:
            raise RadError(f'"{d.name}" recurses without end at compile time', d.where)
        bound = [self._arg_key(a, sc, where) for a in args]
        key = (d.name, tuple(id(b) if isinstance(b, Node) else b for b in bound))
        got = self._calls.get(key)
        if got is not None:
            return got
        params = {}
        for k, p in enumerate(d.params):
            if k < len(bound):
                b = bound[k]
                if isinstance(b, Node):
                    params[p] = _Thunk(("node", b), sc, where)
                else:
                    params[p] = _Thunk(("var", b[1]), _Scope(b[2]), where)
            else:
                params[p] = _Thunk(("missing", p, d.name), sc, where)
        v = self._value(d.expr, _Scope(d.context, params, sc.depth + 1, runtime=runtime), d.where)
        self._calls[key] = v
        return v

    def _limit(self, d: Definition) -> int:
        """How many calls deep a run-time recursion of ``d`` is unrolled: RECURSION_LIMIT where its body
        calls it once, log_f(UNROLLED_COPIES) where it calls it in f places."""
        got = self._limits.get(d.name)
        if got is None:
            f = _calls_of(d.expr, lambda name: self.defs.lookup(name, d.context) is d)
            got = RECURSION_LIMIT if f <= 1 else max(1, int(math.log(UNROLLED_COPIES) / math.log(f) + 1e-9))
            self._limits[d.name] = got
        return got

    def _library_call(self, name: str, args: list, sc: _Scope, where: str) -> Node:
        def val(k):
            return self._value(args[k], sc, where)

        def branch(k):                    # a branch that the ray's values choose
            return self._value(args[k], replace(sc, branch=True), where)

        if name == "if":
            if len(args) != 3:
                raise RadError("if() takes three arguments", where or None)
            c = val(0)
            if c.const:
                return val(1) if c.val > 0.0 else val(2)
            return self.node("if", c, branch(1), branch(2))
        if name == "select":
            n = val(0)
            if n.const:
                k = int(n.val + .5)
                if n.val < -.5 or k >= len(args):
                    raise RadError("select() index out of range", where or None)
                return self.const(len(args) - 1) if k == 0 else val(k)
            return self.node("select", n, *[branch(k) for k in range(1, len(args))])
        if name == "arg":
            n = val(0)
            if n.const:
                k = int(n.val + .5)
                return self.node("nargs") if k < 1 else self.node("arg", val=k)
            return self.node("argdyn", n)
        want = 1 if name in UNARY or name == "rand" else 2 if name == "atan2" else RAY_FUNCS.get(name)
        if name in NOISE:
            want = 3
        if want is not None and len(args) != want:
            raise RadError(f"{name}() takes {want} argument{'s' if want > 1 else ''}", where or None)
        if name in ("min", "max"):
            vals = [val(k) for k in range(len(args))]
            out = vals[0]
            for v in vals[1:]:
                out = self.node(name, out, v)
            return out
        return self.node(name, *[val(k) for k in range(len(args))])


def _calls_of(expr: tuple, calls_it) -> int:
    """How many places of the expression ``expr`` call a function name that ``calls_it`` (the name as
    written, resolved in the definition's context) says is the one counted."""
    n, stack = 0, [expr]
    while stack:
        e = stack.pop()
        if not isinstance(e, tuple) or not e:
            continue
        if e[0] == "call":
            n += bool(calls_it(e[1]))
            stack.extend(e[2])
        else:
            stack.extend(x for x in e[1:] if isinstance(x, tuple))
    return n


def recursion_message(overflows: dict[str, tuple], count: int) -> str:
    """The error for ``count`` evaluations that needed a deeper recursion than a function was unrolled to."""
    name, (where, limit) = next(iter(overflows.items()))
    return (f'{where + ": " if where else ""}"{name}" recursed more than {limit} calls deep at run time '
            f"({count} evaluation{'s' if count != 1 else ''}); rpict-gpu unrolls recursion to that depth")


# ---- code generation -------------------------------------------------------------------------


def argument_text(n: Node) -> str | None:
    """Source text of a pattern's real-argument node (arg(0), arg(k)), or None for another node."""
    if n.op == "nargs":
        return "float(na)"
    if n.op == "arg":
        return f"cal_arg(args, a0, na, {float(n.val)!r})"
    return None

_BINARY = {"+": "+", "-": "-", "*": "*", "/": "/"}
_WARP_UNARY = {"sin": "wp.sin", "cos": "wp.cos", "tan": "wp.tan", "asin": "wp.asin", "acos": "wp.acos",
               "atan": "wp.atan", "exp": "wp.exp", "log": "wp.log", "log10": "wp.log10", "sqrt": "wp.sqrt",
               "floor": "wp.floor", "ceil": "wp.ceil", "erf": "wp.erf", "erfc": "wp.erfc", "rand": "cal_rand"}


def _literal(v: float) -> str:
    if not math.isfinite(v):
        v = math.copysign(3.4e38, v)
    return f"float({v!r})"


class Emitter:
    """Straight-line Warp source for graph nodes, with branches for if and select."""

    def __init__(self, inputs):
        self.inputs = inputs             # node -> source text of a ray channel or argument
        self.lines: list[str] = []
        self.scopes: list[dict] = [{}]
        self.indent = 1
        self.count = 0

    def _new(self) -> str:
        self.count += 1
        return f"v{self.count}"

    def _line(self, s: str) -> None:
        self.lines.append("    " * self.indent + s)

    def _find(self, n: Node):
        for s in reversed(self.scopes):
            if id(n) in s:
                return s[id(n)]
        return None

    def ref(self, n: Node) -> str:
        if n.const:
            return _literal(n.val)
        got = self._find(n)
        if got is not None:
            return got
        # children first, iteratively where they are plain (deep graphs must not recurse in Python)
        stack = [n]
        while stack:
            m = stack[-1]
            if m.const or self._find(m) is not None:
                stack.pop()
                continue
            if m.op in ("if", "select"):
                pend = [m.args[0]] if not m.args[0].const and self._find(m.args[0]) is None else []
            else:
                pend = [a for a in m.args if not a.const and self._find(a) is None]
            if pend:
                stack.extend(pend)
                continue
            stack.pop()
            self.scopes[-1][id(m)] = self._emit(m)
        return self._find(n)

    def _branch(self, target: str, n: Node) -> None:
        self.indent += 1
        self.scopes.append({})
        v = self.ref(n)
        self._line(f"{target} = {v}")
        self.scopes.pop()
        self.indent -= 1

    def _emit(self, n: Node) -> str:
        op = n.op
        if op in ("chan", "arg", "nargs", "overflow"):
            return self.inputs(n)
        v = self._new()
        if op == "if":
            c = self.ref(n.args[0])
            self._line(f"{v} = float(0.0)")
            self._line(f"if {c} > 0.0:")
            self._branch(v, n.args[1])
            self._line("else:")
            self._branch(v, n.args[2])
            return v
        if op == "select":
            k = self._new()
            self._line(f"{k} = int(wp.floor({self.ref(n.args[0])} + 0.5))")
            self._line(f"{v} = float(0.0)")
            self._line(f"if {k} == 0:")
            self._line(f"    {v} = {_literal(len(n.args) - 1)}")
            for j, a in enumerate(n.args[1:], start=1):
                self._line(f"if {k} == {j}:")
                self._branch(v, a)
            return v
        a = [self.ref(x) for x in n.args]
        if op in _BINARY:
            self._line(f"{v} = {a[0]} {_BINARY[op]} {a[1]}")
        elif op == "neg":
            self._line(f"{v} = -{a[0]}")
        elif op == "^":
            e = n.args[1]
            if e.const and e.val == int(e.val) and 2 <= abs(e.val) <= 4:
                prod = " * ".join([a[0]] * int(abs(e.val)))
                self._line(f"{v} = {prod}" if e.val > 0 else f"{v} = 1.0 / ({prod})")
            else:
                self._line(f"{v} = cal_pow({a[0]}, {a[1]})")
        elif op in _WARP_UNARY:
            self._line(f"{v} = {_WARP_UNARY[op]}({a[0]})")
        elif op == "atan2":
            self._line(f"{v} = wp.atan2({a[0]}, {a[1]})")
        elif op in ("min", "max"):
            self._line(f"{v} = wp.{op}({a[0]}, {a[1]})")
        elif op == "argdyn":
            self._line(f"{v} = cal_arg(args, a0, na, {a[0]})")
        elif op == "source_theta":
            self._line(f"{v} = cal_source_theta(pr)")
        elif op == "source_phi":
            self._line(f"{v} = cal_source_phi(pr, {a[0]})")
        elif op == "source_corr":
            self._line(f"{v} = cal_source_corr(pr, args, a0, na, {a[0]}, {a[1]})")
        elif op == "data":
            self._line(f"{v} = cal_data(dat, pr.data[{n.val}], {', '.join(a)})")
        elif op in NOISE:
            self._line(f"{v} = cal_{op}({a[0]}, {a[1]}, {a[2]})")
        else:
            raise RadError(f"cannot compile {op}()")
        return v


def emit_function(name: str, outputs: list[Node], inputs, signature: str) -> str:
    """Source of ``@wp.func name(signature) -> vec3`` returning the outputs (1 is repeated, 3 are a colour)."""
    em = Emitter(inputs)
    refs = [em.ref(o) for o in outputs]
    if len(refs) == 1:
        refs = refs * 3
    body = "\n".join(em.lines)
    return (f"@wp.func\ndef {name}({signature}) -> wp.vec3:\n{body}\n"
            f"    return wp.vec3({refs[0]}, {refs[1]}, {refs[2]})\n")
