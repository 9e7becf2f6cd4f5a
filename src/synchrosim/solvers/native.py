"""numpy's own SIMD inner loops, called from compiled code: one call per chunk, not one per pass.

numpy's ufuncs for tanh, tan, arctanh, arctan, expm1 and log1p are
SIMD-dispatched (AVX2/AVX-512) and cost 1-3 ns per float64 element; numba's
compiled code calls scalar libm instead (10-20 ns). :mod:`synchrosim.solvers.vector`
therefore evaluates them with numpy. Called from Python between the compiled
passes, every call releases and retakes the GIL; with a thread per core, a
thread that finishes a pass while the other holds the GIL waits for it (measured
on the 2-core machine: about 30 us a call, a third more time per chunk).

This module lets a compiled function call the very same numpy loops:

- :func:`loop_table` reads each ufunc's float64 inner loop (``d->d``) from its
  ``PyUFuncObject`` (the ``functions``, ``data``, ``types`` and ``ntypes``
  fields of numpy's public C struct) and checks, on values that include
  zeros, infinities, NaN and each function's edges, that calling it gives the
  ufunc's results to the last bit. If anything differs (another numpy, another
  layout), it returns None and the caller keeps calling the ufuncs from Python.
- :func:`call_loop` (a numba intrinsic) calls such a loop from compiled code;
  :func:`address` gives an array's data address; ``pointer_f8`` and its kin view an
  address as a typed pointer (for ``numba.carray``), so that compiled code can
  read an input column of any of the usual dtypes without a copy.

Only the compiled module imports this one: the interpreted lanes
(:mod:`synchrosim.solvers.interpreted`) call the ufuncs themselves.
"""

from __future__ import annotations

import ctypes
import functools
import os

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["address", "call_loop", "copy_bytes", "DTYPE_KINDS", "loop_table", "pointer_f8", "pointer_f4",
           "pointer_i8", "pointer_i4", "pointer_i2", "pointer_i1", "pointer_u8", "pointer_u4", "pointer_u2", "pointer_u1"]


@intrinsic
def address(typingctx, arr):
    """The data address of a numpy array, as an int64."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, sig, args):
        a = context.make_array(sig.args[0])(context, builder, args[0])
        return builder.ptrtoint(a.data, ir.IntType(64))

    return types.int64(arr), codegen


@intrinsic
def call_loop(typingctx, fn, args, dims, steps, data):
    """Call the ufunc inner loop at address ``fn`` as numpy does:
    ``fn(char **args, npy_intp const *dimensions, npy_intp const *steps, void *data)``, every
    argument given as an int64 address."""
    for t in (fn, args, dims, steps, data):
        if not isinstance(t, types.Integer):
            return None

    def codegen(context, builder, signature, llargs):
        p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [p, p, p, p])
        f = builder.inttoptr(llargs[0], fnty.as_pointer())
        builder.call(f, [builder.inttoptr(v, p) for v in llargs[1:]])
        return context.get_dummy_value()

    return types.void(fn, args, dims, steps, data), codegen


@intrinsic
def copy_bytes(typingctx, dst, src, nbytes):
    """memcpy(dst, src, nbytes), every argument an int64 (addresses, and a count of bytes)."""
    for t in (dst, src, nbytes):
        if not isinstance(t, types.Integer):
            return None

    def codegen(context, builder, signature, llargs):
        p = ir.IntType(8).as_pointer()
        d, s_ = (builder.inttoptr(v, p) for v in llargs[:2])
        cgutils.raw_memcpy(builder, d, s_, llargs[2], 1)
        return context.get_dummy_value()

    return types.void(dst, src, nbytes), codegen


def _pointer(dtype):
    @intrinsic
    def pointer(typingctx, addr):
        if not isinstance(addr, types.Integer):
            return None
        pt = types.CPointer(dtype)

        def codegen(context, builder, sig, args):
            return builder.inttoptr(args[0], context.get_value_type(pt))

        return pt(addr), codegen

    return pointer


#: numpy dtypes a compiled pass reads through a typed pointer, by kind code (1, 2, ...; 0 is "a number
#: shared by every row").
DTYPE_KINDS = {np.dtype(np.float64): 1, np.dtype(np.float32): 2, np.dtype(np.int64): 3, np.dtype(np.int32): 4,
               np.dtype(np.int16): 5, np.dtype(np.int8): 6, np.dtype(np.uint64): 7, np.dtype(np.uint32): 8,
               np.dtype(np.uint16): 9, np.dtype(np.uint8): 10}
# one pointer intrinsic per kind of DTYPE_KINDS, in its order
pointer_f8, pointer_f4, pointer_i8, pointer_i4, pointer_i2, pointer_i1, pointer_u8, pointer_u4, pointer_u2, pointer_u1 = (
    _pointer(getattr(types, dt.name)) for dt in DTYPE_KINDS)

# numpy's PyUFuncObject (numpy/_core/include/numpy/ufuncobject.h): PyObject_HEAD, int nin, nout, nargs,
# identity; PyUFuncGenericFunction *functions; void *const *data; int ntypes, reserved1; const char *name,
# *types
_HEAD = ctypes.sizeof(ctypes.c_ssize_t) + ctypes.sizeof(ctypes.c_void_p)
_INT = ctypes.sizeof(ctypes.c_int)
_PTR = ctypes.sizeof(ctypes.c_void_p)
_NARGS = _HEAD + 2 * _INT
_FUNCTIONS = _HEAD + 4 * _INT
_DATA = _FUNCTIONS + _PTR
_NTYPES = _DATA + _PTR
_NAME = _NTYPES + 2 * _INT
_TYPES = _NAME + _PTR

#: numpy major versions whose ``PyUFuncObject`` starts with the fields above (1.x and 2.x).
_KNOWN_MAJORS = ("1", "2")

_LOOP = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)


def _float64_loop(uf):
    """(function address, data address) of ufunc ``uf``'s d->d loop, or None."""
    base = id(uf)
    if ctypes.c_int.from_address(_NARGS + base).value != 2 or uf.nin != 1 or uf.nout != 1:
        return None
    ntypes = ctypes.c_int.from_address(base + _NTYPES).value
    name = ctypes.c_char_p.from_address(base + _NAME).value
    if ntypes != uf.ntypes or name is None or name.decode("ascii", "replace") != uf.__name__:
        return None
    codes = ctypes.string_at(ctypes.c_void_p.from_address(base + _TYPES).value, 2 * ntypes)
    d = np.dtype(np.float64).num
    for i in range(ntypes):
        if codes[2 * i] == d and codes[2 * i + 1] == d:
            if uf.types[i] != "d->d":
                return None
            fn = ctypes.c_void_p.from_address(ctypes.c_void_p.from_address(base + _FUNCTIONS).value + _PTR * i).value
            table = ctypes.c_void_p.from_address(base + _DATA).value
            data = ctypes.c_void_p.from_address(table + _PTR * i).value if table else None
            return (fn, data or 0) if fn else None
    return None


def _probe_values(uf) -> np.ndarray:
    """Arguments that reach every branch of a loop: specials, tiny and huge values, each function's edges,
    and random values over the ranges the solver uses (an odd count: the loop's remainder lanes too)."""
    rng = np.random.default_rng(20261215)
    special = [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, -5e-324, 1e-300, 1e-8, 1e-4, 0.05, 0.5, 1.0, -1.0,
               1.0 - 2.0 ** -53, -1.0 + 2.0 ** -53, 1.0 + 2.0 ** -52, 0.5 * np.pi, -0.5 * np.pi, np.pi, 20.0, 710.0,
               -745.0, 1e300, -1e300]
    return np.concatenate([special, rng.uniform(-1.0, 1.0, 4001), rng.uniform(-40.0, 40.0, 4001),
                           rng.standard_cauchy(2001)])


@functools.lru_cache(maxsize=None)
def loop_table(names: tuple) -> np.ndarray | None:
    """The float64 inner loops of the numpy ufuncs ``names`` as an int64 array (function, data) per
    ufunc, each checked bit for bit against the ufunc itself; None if one cannot be found or differs, under
    a numpy major version other than 1 and 2, or with ``SYNCHROSIM_NATIVE_LOOPS=0`` in the environment
    (the passes then call the ufuncs from Python, with the same results)."""
    if os.environ.get("SYNCHROSIM_NATIVE_LOOPS", "").strip().lower() in ("0", "off", "no", "false"):
        return None
    if np.__version__.split(".")[0] not in _KNOWN_MAJORS:
        return None                            # a numpy whose PyUFuncObject this module has not read
    out = np.zeros(2 * len(names), dtype=np.int64)
    for i, name in enumerate(names):
        uf = getattr(np, name)
        try:
            found = _float64_loop(uf)
        except (ValueError, OSError):          # pragma: no cover - an unreadable struct
            found = None
        if found is None:
            return None
        fn, data = found
        x = _probe_values(uf)
        y = np.empty_like(x)
        with np.errstate(all="ignore"):
            want = uf(x)
            args = (ctypes.c_void_p * 2)(x.ctypes.data, y.ctypes.data)
            dims = (ctypes.c_ssize_t * 1)(x.size)
            steps = (ctypes.c_ssize_t * 2)(x.itemsize, y.itemsize)
            _LOOP(fn)(args, dims, steps, data or None)
        if not np.array_equal(y.view(np.int64), want.view(np.int64)):
            return None
        out[2 * i], out[2 * i + 1] = fn, data
    return out
