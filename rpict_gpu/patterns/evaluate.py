"""Calc-language expressions evaluated on a Warp device over rows of inputs, as rcalc evaluates them.

``evaluate(["f($1, $2)"], x, files=["my.cal"])`` compiles the expressions
with the same code generator the patterns use, ``$n`` reading column n-1 of
``x``, and returns one column per expression.  The tests compare it with
real rcalc; it is also a quick way to see what a .cal file computes.
"""

from __future__ import annotations

import numpy as np

from radparse.calc import Definitions, parse_expression
from radparse.errors import RadError

from .calcgen import CalcCompiler, argument_text, emit_function, recursion_message
from .table import load_generated

SIGNATURE = ("xin: wp.array2d(dtype=float), row: int, args: wp.array(dtype=float), a0: int, na: int, "
             "overflow: wp.array(dtype=wp.int32)")


def _inputs(n) -> str:
    if n.op == "overflow":
        return "cal_overflow(overflow)"
    if n.op == "chan":
        return f"xin[row, {n.val - 1}]"
    t = argument_text(n)
    if t is None:
        raise RadError(f"cannot compile {n.op}")
    return t


def evaluate(exprs: list[str], inputs, files=(), text: str = "", searchpath: str | None = None,
             device=None, args=()) -> np.ndarray:
    import warp as wp
    defs = Definitions()
    for f in files:                          # rcalc -f: read in the global context
        defs.load(f, searchpath, context="")
    if text:
        defs.parse(text, "<-e>")
    cc = CalcCompiler(defs)
    funcs = []
    for k, e in enumerate(exprs):
        node = cc.compile(parse_expression(e), "")
        funcs.append(emit_function(f"expr_{k}", [node], _inputs, SIGNATURE))
    body = "".join(f"    v = expr_{k}(xin, row, args, 0, args.shape[0], overflow)\n    out[row, {k}] = v[0]\n"
                   for k in range(len(exprs)))
    source = ("import warp as wp\nfrom rpict_gpu.patterns.builtins import cal_arg, cal_overflow, cal_pow, cal_rand"
              "  # noqa: F401\n"
              "from rpict_gpu.patterns.noise import cal_fnoise3, cal_noise3, cal_noise3x, cal_noise3y, cal_noise3z"
              "  # noqa: F401\n\n"
              + "\n".join(funcs)
              + "\n\n@wp.kernel\ndef calc_kernel(xin: wp.array2d(dtype=float), out: wp.array2d(dtype=float), "
                "args: wp.array(dtype=float), overflow: wp.array(dtype=wp.int32)):\n    row = wp.tid()\n" + body)
    _, mod = load_generated(source, "rpict_gpu_calc")
    x = np.ascontiguousarray(np.atleast_2d(np.asarray(inputs, np.float32)))
    xin = wp.array(x, dtype=float, device=device)
    out = wp.zeros((x.shape[0], len(exprs)), dtype=float, device=device)
    a = wp.array(np.asarray(args, np.float32).reshape(-1) if len(args) else np.zeros(1, np.float32), dtype=float,
                 device=device)
    overflow = wp.zeros(1, dtype=wp.int32, device=device)
    wp.launch(mod.calc_kernel, dim=x.shape[0], inputs=[xin, out, a, overflow], device=device)
    count = int(overflow.numpy()[0])
    if count:
        raise RadError(recursion_message(cc.overflows, count))
    return out.numpy()
