"""The passes of :mod:`synchrosim.solvers.vector` run by the interpreter over all lanes at once.

Before numba is loaded, a small batch runs the lanes' own source in the
interpreter (:func:`synchrosim.solvers.interpreted.vector`). Run lane by lane,
that costs some 50 us a lane in Python arithmetic. The passes are
straight-line code in which every lane does the same operations (both arms of
a choice are computed and one is selected), so the same source can run on
numpy arrays holding every lane of a chunk: the loop ``for j in range(m):``
becomes ``j = arange(m)`` (the rows ``b[ROW + j]`` become gathers and
scatters of whole rows), and each construct that Python evaluates for one
value becomes numpy's elementwise one:

- ``a if c else b`` -> ``where(c, a, b)``; ``and``, ``or``, ``not`` ->
  ``logical_and``, ``logical_or``, ``logical_not``; ``a < b < c`` -> ``(a < b) & (b < c)``;
- ``min(a, b)``, ``max(a, b)`` -> the same selections numba and Python make
  (``b if b < a else a``), not numpy's NaN-propagating ones; ``int(x)`` -> a cast;
- a count over lanes (``n += ...`` in the lane loop) -> the sum over the lanes;
- ``if cond: b[...] = v`` -> a masked store; ``if cond: break`` in a loop over
  steps -> break when ``cond`` holds in every lane (a lane that is done is left
  unchanged by a step, so the lanes may step together);
- a function made of ``if cond: return (...)`` branches -> one return of
  nested selections, element by element.

Every elementwise operation is the IEEE operation the compiled lanes make
(numpy's +, -, *, /, sqrt, floor, copysign and abs are exact or correctly
rounded, like the scalar ones), and the scalar libm functions of
``_halley_scalar`` stay the C library's, called per element; so the arrays
give the compiled passes' results to the last bit (tests/test_vector.py,
tests/test_native_lanes.py), but for the sign of a NaN in the rows left to the
exact kernel, which it overwrites (LLVM does not keep NaN signs).
Any other construct in a listed function is refused when the module is
loaded, so a change to the passes cannot silently run differently here.

The transformed module is compiled once and its code object kept beside the
numba kernels (:func:`synchrosim.solvers.kernel_cache.cache_dir`), keyed by the
source's hash; a later process loads it in about a millisecond.
"""

from __future__ import annotations

import ast
import hashlib
import marshal
import math
import os
import sys
import types

import numpy as np

__all__ = ["transform", "code_for", "HELPERS", "LaneSourceError"]


class LaneSourceError(RuntimeError):
    """A listed lane function uses a construct this module does not translate."""


def _where(c, a, b):
    return np.where(c, a, b)


def _min(a, b):
    """Python's and numba's min(a, b): b if b < a else a (a NaN in b keeps a)."""
    return np.where(b < a, b, a)


def _max(a, b):
    """Python's and numba's max(a, b): b if b > a else a."""
    return np.where(b > a, b, a)


def _int(x):
    """int(x) for each lane (truncation; lanes whose value is not finite are never used)."""
    return np.asarray(x).astype(np.int64)


def _sum(x):
    return int(np.sum(x))


def _all(x):
    return bool(np.all(x))


def _lanes(m):
    return np.arange(m)


def _elementwise(f, special):
    """The C library's scalar ``f`` on each element (the compiled lanes' libm); numpy's ``special`` (the
    same values) where the argument is not finite, where Python's ``math`` would raise instead."""
    def g(x):
        x = np.asarray(x, dtype=np.float64)
        out = special(x)
        finite = np.isfinite(x)
        if finite.any():
            out[finite] = [f(v) for v in x[finite].tolist()]
        return out
    return g


#: The names the transformed source calls, put into the module's namespace.
HELPERS = {"_lw_where": _where, "_lw_and": np.logical_and, "_lw_or": np.logical_or, "_lw_not": np.logical_not,
           "_lw_min": _min, "_lw_max": _max, "_lw_int": _int, "_lw_sum": _sum, "_lw_all": _all, "_lw_lanes": _lanes}

#: What the listed functions see as ``math.tanh`` and ``math.tan``: libm per element.
LIBM = {"tanh": _elementwise(math.tanh, np.tanh), "tan": _elementwise(math.tan, np.tan)}


def _call(name, *args):
    return ast.Call(func=ast.Name(id=name, ctx=ast.Load()), args=list(args), keywords=[])


class _Lanes(ast.NodeTransformer):
    def __init__(self, fname):
        self.fname = fname
        self.lane_depth = 0

    def _refuse(self, node, what):
        raise LaneSourceError(f"{self.fname}, line {node.lineno}: {what} has no elementwise translation")

    # expressions
    def visit_IfExp(self, node):
        self.generic_visit(node)
        return ast.copy_location(_call("_lw_where", node.test, node.body, node.orelse), node)

    def visit_BoolOp(self, node):
        for v in node.values:      # `x or 7.0` gives a value, not a truth: no elementwise logical form
            if isinstance(v, (ast.Subscript, ast.BinOp)) or (isinstance(v, ast.Constant) and not isinstance(v.value, bool)):
                self._refuse(node, "and/or of a value that is not a truth")
        self.generic_visit(node)
        fn = "_lw_and" if isinstance(node.op, ast.And) else "_lw_or"
        out = node.values[0]
        for v in node.values[1:]:
            out = _call(fn, out, v)
        return ast.copy_location(out, node)

    def visit_UnaryOp(self, node):
        self.generic_visit(node)
        if isinstance(node.op, ast.Not):
            return ast.copy_location(_call("_lw_not", node.operand), node)
        return node

    def visit_Compare(self, node):
        self.generic_visit(node)
        if len(node.ops) == 1:
            return node
        left, parts = node.left, []
        for op, right in zip(node.ops, node.comparators):
            parts.append(ast.Compare(left=left, ops=[op], comparators=[right]))
            left = right
        out = parts[0]
        for p in parts[1:]:
            out = _call("_lw_and", out, p)
        return ast.copy_location(out, node)

    def visit_Call(self, node):
        self.generic_visit(node)
        if isinstance(node.func, ast.Name):
            if node.func.id in ("min", "max"):
                if len(node.args) != 2 or node.keywords:
                    self._refuse(node, f"{node.func.id}() of other than two arguments")
                return ast.copy_location(_call("_lw_" + node.func.id, *node.args), node)
            if node.func.id == "int":
                return ast.copy_location(_call("_lw_int", *node.args), node)
        return node

    # statements
    def visit_For(self, node):
        lane = (isinstance(node.target, ast.Name) and node.target.id == "j" and isinstance(node.iter, ast.Call)
                and isinstance(node.iter.func, ast.Name) and node.iter.func.id == "range" and len(node.iter.args) == 1)
        if node.orelse:
            self._refuse(node, "a for loop with else")
        if not lane:
            node.iter = self.visit(node.iter)
            node.body = [s for stmt in node.body for s in _as_list(self.visit(stmt))]
            return node
        self.lane_depth += 1
        body = [s for stmt in node.body for s in _as_list(self.visit(stmt))]
        self.lane_depth -= 1
        head = ast.Assign(targets=[ast.Name(id="j", ctx=ast.Store())], value=_call("_lw_lanes", node.iter.args[0]))
        return [ast.copy_location(head, node)] + body

    def visit_AugAssign(self, node):
        if self.lane_depth:
            # in a lane loop only a count: n += (1 if c else 0), the sum over the lanes
            count = (isinstance(node.target, ast.Name) and isinstance(node.op, ast.Add)
                     and isinstance(node.value, ast.IfExp)
                     and all(isinstance(a, ast.Constant) and type(a.value) is int
                             for a in (node.value.body, node.value.orelse)))
            if not count:
                self._refuse(node, "an augmented assignment in a lane loop other than a count n += 1 if c else 0")
            self.generic_visit(node)
            node.value = _call("_lw_sum", node.value)
            return node
        self.generic_visit(node)
        return node

    def visit_If(self, node):
        if node.orelse:
            self._refuse(node, "if ... else")
        test = self.visit(node.test)
        if len(node.body) == 1 and isinstance(node.body[0], ast.Break):
            return ast.copy_location(ast.If(test=_call("_lw_all", test), body=node.body, orelse=[]), node)
        if (len(node.body) == 1 and isinstance(node.body[0], ast.Assign) and len(node.body[0].targets) == 1
                and isinstance(node.body[0].targets[0], ast.Subscript)):
            target = node.body[0].targets[0]
            value = self.visit(node.body[0].value)
            old = ast.Subscript(value=target.value, slice=target.slice, ctx=ast.Load())
            return ast.copy_location(ast.Assign(targets=[target], value=_call("_lw_where", test, value, old)), node)
        self._refuse(node, "this if statement")

    def visit_While(self, node):
        self._refuse(node, "a while loop")


def _return_chain(fn: ast.FunctionDef) -> None:
    """``if c1: return A`` ... ``return Z`` (tuples of one length) -> ``return (where(c1, A[i], ...))``."""
    body = fn.body
    k = len(body) - 1
    if not (k >= 0 and isinstance(body[k], ast.Return)):
        return
    start = k
    while start > 0 and isinstance(body[start - 1], ast.If) and not body[start - 1].orelse and \
            len(body[start - 1].body) == 1 and isinstance(body[start - 1].body[0], ast.Return):
        start -= 1
    if start == k:
        return
    branches = [(s.test, s.body[0].value) for s in body[start:k]]
    last = body[k].value
    values = [v for _, v in branches] + [last]
    if not all(isinstance(v, ast.Tuple) for v in values) or len({len(v.elts) for v in values}) != 1:
        raise LaneSourceError(f"{fn.name}: its returns are not tuples of one length")
    elts = []
    for i in range(len(last.elts)):
        out = last.elts[i]
        for test, value in reversed(branches):
            out = ast.IfExp(test=test, body=value.elts[i], orelse=out)
        elts.append(out)
    fn.body = body[:start] + [ast.copy_location(ast.Return(value=ast.Tuple(elts=elts, ctx=ast.Load())), body[start])]


def transform(source, filename: str, names) -> ast.Module:
    """The module ``source`` (text, or its parsed tree) with the functions ``names`` translated to run on
    arrays of lanes."""
    tree = ast.parse(source, filename) if isinstance(source, str) else source
    names = set(names)
    found = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name in names:
            found.add(node.name)
            _return_chain(node)
            tx = _Lanes(node.name)
            node.body = [s for stmt in node.body for s in _as_list(tx.visit(stmt))]
    missing = names - found
    if missing:
        raise LaneSourceError(f"lane functions not found in {filename}: {', '.join(sorted(missing))}")
    return ast.fix_missing_locations(tree)


def _as_list(x):
    return x if isinstance(x, list) else [x]


def _lane_names(tree: ast.Module) -> tuple:
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "ARRAY_LANES" for t in node.targets):
            return tuple(ast.literal_eval(node.value))
    raise LaneSourceError("the module does not list its ARRAY_LANES")


_MAGIC = b"synchrosim-array-lanes\0"


def _read_cached(path):
    """The code object in a cache file, or None if it is missing, damaged or not a code object."""
    try:
        with open(path, "rb") as f:
            blob = f.read()
    except OSError:
        return None
    head, digest, payload = blob[:len(_MAGIC)], blob[len(_MAGIC):len(_MAGIC) + 32], blob[len(_MAGIC) + 32:]
    if head != _MAGIC or hashlib.sha256(payload).digest() != digest:
        return None
    try:
        code = marshal.loads(payload)
    except (EOFError, ValueError, TypeError):
        return None
    return code if isinstance(code, types.CodeType) else None


def _write_cached(where, path, code) -> None:
    """Write ``code`` to ``path`` whole or not at all (:func:`synchrosim.io.atomic_path`), and drop the
    translations beside it that are a week older (the cache is best effort: a failure is ignored)."""
    from ..errors import InputError
    from ..io import atomic_path

    payload = marshal.dumps(code)
    try:
        with atomic_path(path) as tmp:
            tmp.write_bytes(_MAGIC + hashlib.sha256(payload).digest() + payload)
        newest = os.path.getmtime(path) - 7 * 86400
        for old in os.listdir(where):
            full = os.path.join(where, old)
            if old.startswith("array_lanes_") and old.endswith(".marshal") and os.path.getmtime(full) < newest:
                os.remove(full)
    except (InputError, OSError):
        pass


def code_for(source: str, filename: str):
    """The compiled code of ``source`` with its ``ARRAY_LANES`` functions translated, from the disk cache
    when it holds it (keyed by the source, this module and the Python version; a damaged file is made
    again)."""
    from .kernel_cache import cache_dir

    with open(__file__, "rb") as f:
        me = f.read()
    key = hashlib.sha256(source.encode() + b"\0" + me + sys.version.encode()).hexdigest()[:24]
    where = cache_dir()
    path = os.path.join(where, f"array_lanes_{key}.marshal") if where else None
    if path and os.path.exists(path):
        code = _read_cached(path)
        if code is not None:
            return code
    tree = ast.parse(source, filename)
    code = compile(transform(tree, filename, _lane_names(tree)), filename, "exec")
    if path:
        _write_cached(where, path, code)
    return code
