"""The calc language: our reader and the Warp code it compiles to, against real rcalc.

Inputs are float32 numbers (exact in rcalc's text), so both programs see
the same values; ours computes in float32, Radiance in double: the
tolerance is float32's, a few units in the fifth significant digit.
"""

from __future__ import annotations

import glob
import os

import numpy as np
import pytest

from radparse.calc import Definitions, context_of, parse_expression
from radparse.errors import RadError
from rpict_gpu.patterns.evaluate import evaluate
from radiance_tools import LIB, SCENES, run


def rcalc(exprs: list[str], x: np.ndarray, files=(), text: str = "") -> np.ndarray:
    src = "".join(f"$${k + 1}={e};" for k, e in enumerate(exprs))
    cmd = ["rcalc"]
    for f in files:
        cmd += ["-f", f]
    if text:
        cmd += ["-e", text]
    cmd += ["-e", src.replace("$$", "$")]
    data = "\n".join(" ".join(f"{float(v):.17g}" for v in row) for row in x).encode()  # exact float32 values
    out = run(cmd, input=data)
    return np.array([[float(v) for v in line.split()] for line in out.decode().splitlines()])


def close(ours, ref, rtol=3e-5):
    ours, ref = np.asarray(ours, np.float64), np.asarray(ref, np.float64)
    scale = np.maximum(np.nanmax(np.abs(ref), axis=0, keepdims=True), 1.0)
    return (np.abs(ours - ref) <= rtol * np.abs(ref) + 3e-6 * scale) | (np.isnan(ours) & np.isnan(ref))


def inputs(n=64, cols=3, lo=-3.0, hi=3.0, seed=1):
    return np.random.default_rng(seed).uniform(lo, hi, (n, cols)).astype(np.float32)


def test_every_library_and_scene_cal_file_parses():
    files = sorted(glob.glob(str(LIB / "*.cal"))) + sorted(glob.glob(str(SCENES / "**" / "*.cal"), recursive=True))
    assert len(files) > 50
    for f in files:
        d = Definitions()
        with open(f, encoding="latin-1") as fh:
            d.parse(fh.read(), os.path.basename(f), context_of(os.path.basename(f)))
        assert d.defs or d.outputs, f


def test_syntax_errors_name_file_and_line():
    d = Definitions()
    with pytest.raises(RadError) as e:
        d.parse("a = 1;\n{ comment {nested} }\nb = (2 + ;\n", "bad.cal")
    assert str(e.value).startswith("bad.cal:3:")
    with pytest.raises(RadError):
        parse_expression("1 +* 2")


def test_precedence_as_calexpr():
    # -x^2 is (-x)^2; ^ is right associative; 2^-x is 2^(-x); unary minus of a number folds
    assert parse_expression("-x^2") == ("^", ("neg", ("var", "x")), ("num", 2.0))
    assert parse_expression("a^b^c") == ("^", ("var", "a"), ("^", ("var", "b"), ("var", "c")))
    assert parse_expression("a-b-c") == ("-", ("-", ("var", "a"), ("var", "b")), ("var", "c"))
    assert parse_expression("2^-x") == ("^", ("num", 2.0), ("neg", ("var", "x")))


OPERATORS = ["$1+$2*$3", "$1-$2-$3", "$1/$2/$3", "-$1^2", "$1^2^.5", "2^-$1", "-(-$1)", "$1*-$2",
             "abs1($1)^3", "abs1($1)^.37", "sin($1)", "cos($2)", "tan($3)", "asin($1/3)", "acos($2/3)",
             "atan($3)", "atan2($1,$2)", "exp($1)", "log(abs1($2))", "log10(abs1($3))", "sqrt(abs1($1))",
             "floor($2)", "ceil($3)", "if($1, $2, $3)", "select(1+floor(abs1($1)), $1, $2, $3, 4)",
             "select(0, $1, $2)", "min($1,$2,$3)", "max($1, $2)", "rand($1)", "erf($1)", "erfc($2)",
             "f2($1, $2)", "fact(6) + $1", "apply(sq2, $2)", "1.5e-1*$3 + .5E+1"]
DEFS = ("abs1(x) : if(x, x, -x) + 1e-3; f2(a, b) = a*b - b/a; fact(n) = if(n-1.5, n*fact(n-1), 1); "
        "sq2(x) = x*x; apply(f, x) = f(x) + f(2*x);")


def test_operators_and_library_functions_match_rcalc():
    x = inputs()
    exprs = [e for e in OPERATORS if e not in ("erf($1)", "erfc($2)")]  # rcalc has no erf (rt's funset adds it)
    ours = evaluate(exprs, x, text=DEFS)
    ref = rcalc(exprs, x, text=DEFS)
    ok = close(ours, ref)
    bad = [exprs[j] for j in range(len(exprs)) if not ok[:, j].all()]
    assert not bad, bad
    erf = evaluate(["erf($1)", "erfc($2)"], x)
    from math import erf as merf, erfc as merfc
    assert np.allclose(erf[:, 0], [merf(v) for v in x[:, 0]], atol=2e-6)
    assert np.allclose(erf[:, 1], [merfc(v) for v in x[:, 1]], atol=2e-6)


def test_rayinit_functions_match_rcalc():
    x = inputs(cols=5, lo=-1.2, hi=1.2)
    exprs = ["Acos($1)", "Asin($2)", "Atan2($1, $2)", "Exp($3*50)", "Sqrt($4)", "bound(-.5, $1, .5)",
             "and($1, $2)", "or($1, $2)", "not($3)", "xor($1, $2)", "abs($1)", "sgn($2)", "sq($3)",
             "inside(-.5, $1, .5)", "frac($1*7)", "mod($1*9, 2)", "tri($2*5, 1.5)", "linterp($1, $2, $3)",
             "clip($1)", "noneg($2)", "grey($1, $2, $3)", "clipgrey($1, $2, $3)", "fade($1, $2, 5*$3)",
             "hermite($1, $2, $3, $4, $5)", "bezier($1, $2, $3, $4, $5)", "bspline($1, $2, $3, $4, $5)",
             "dot(V, W)", "cross(1, V, W)", "cross(3, V, W)", "unif2norm(.5 + $1/3)"]
    text = "V(i) = select(i, $1, $2, $3); W(i) = select(i, $4, $5, $1);"
    rayinit = str(LIB / "rayinit.cal")
    ours = evaluate(exprs, x, files=[rayinit], text=text)
    ref = rcalc(exprs, x, files=[rayinit], text=text)
    ok = close(ours, ref)
    bad = [exprs[j] for j in range(len(exprs)) if not ok[:, j].all()]
    assert not bad, bad


SKY_ARGS = {  # gensky's skyfunc arguments (A1 type, A2 zenith, A3 ground, A4 normalisation, A5-7 sun)
    "clear": "1 13.2 2.9 4.5 0.3 -0.5 0.81", "overcast": "2 8.0 1.6 1 0 0 1", "uniform": "3 5.0 1.0 1 0 0 1",
    "intermediate": "4 10.1 2.2 3.8 -0.2 0.4 0.89"}


@pytest.mark.parametrize("sky", sorted(SKY_ARGS))
def test_skybright_matches_rcalc(sky):
    # skybright.cal's skybr as a function of direction, the A arguments as gensky writes them
    rng = np.random.default_rng(3)
    d = rng.normal(size=(96, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d.astype(np.float32)
    vals = SKY_ARGS[sky].split()
    text = "Dx=$1; Dy=$2; Dz=$3; " + "".join(f"A{k + 1}={v}; " for k, v in enumerate(vals))
    files = [str(LIB / "rayinit.cal"), str(LIB / "skybright.cal")]
    ours = evaluate(["skybr"], d, files=files, text=text)
    ref = rcalc(["skybr"], d, files=files, text=text)
    assert close(ours, ref, rtol=1e-4).all()


def test_perezlum_matches_rcalc():
    # gendaylit's perezlum.cal: A1-A2 diffuse normalisation and ground, A3-A7 Perez coefficients, A8-A10 sun
    rng = np.random.default_rng(4)
    d = rng.normal(size=(96, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d = d.astype(np.float32)
    vals = "3.46 0.46 -1.02 -0.43 3.49 -2.73 0.48 0.35 -0.49 0.80".split()
    text = "Dx=$1; Dy=$2; Dz=$3; " + "".join(f"A{k + 1}={v}; " for k, v in enumerate(vals))
    files = [str(LIB / "rayinit.cal"), str(LIB / "perezlum.cal")]
    ours = evaluate(["skybright"], d, files=files, text=text)
    ref = rcalc(["skybright"], d, files=files, text=text)
    assert close(ours, ref, rtol=1e-4).all()


# recursions whose depth the values decide at run time: a swap (at most one call deep, two where both
# arguments are large: the shape of Radiance's weave.cal) and a staircase (one call per unit of x)
RUNTIME_RECURSION = """
fold(a, b) = if(a - .5, if(a - .55, fold(b, 1.05 - a), .1), if(b - .5, fold(1.05 - b, a) + .01, .3 * a + b));
stair(x, n) = if(x - 1, stair(x - 1, n + 1), .1 * n + .05 * x);
"""


def test_recursion_decided_at_run_time_matches_rcalc():
    x = inputs(256, lo=0.0, hi=1.0)
    x[:, 2] *= 6.0                                  # the staircase: 0 to 5 calls deep
    exprs = ["fold($1, $2)", "stair($3, 0)"]
    assert close(evaluate(exprs, x, text=RUNTIME_RECURSION), rcalc(exprs, x, text=RUNTIME_RECURSION)).all()


def test_recursion_deeper_than_the_unrolling_is_a_clear_error():
    """A recursion that needs more calls than calcgen unrolls (16 for one call site) for some inputs: an error that names
    the function and the limit, never a wrong value."""
    x = inputs(64, lo=0.0, hi=20.0)
    with pytest.raises(RadError, match='"stair" recursed more than 16 calls deep at run time'):
        evaluate(["stair($1, 0)"], x, text=RUNTIME_RECURSION)
    with pytest.raises(RadError, match="recurses without end at compile time"):
        evaluate(["g($1)"], inputs(4), text="g(x) = g(x + 1) * 2;")
    with pytest.raises(RadError, match="undefined variable"):
        evaluate(["nosuch + $1"], inputs(4))
