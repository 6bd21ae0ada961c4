"""Raw data pointers for the numba kernels: indexing without reference counting or bounds.

A numba array view (``F[d]``, ``ws[i]``, a slice) is a new array structure whose memory
record is reference counted, and every ``a[i]`` with a signed index is wrapped around for
negative values. The kernels instead take the data pointer of each state array once at the
entry point (:func:`data_ptr`) and index it with computed non-negative offsets
(``F[row + off[field] + i]``): no views, no reference-counting calls, no wrap-around
selects. The caller keeps the arrays alive during the call.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic
from numba.np.arrayobj import make_array


@intrinsic
def data_ptr(typingctx, a):
    """The data pointer of array ``a`` (``CPointer(dtype)``), without touching its memory
    record."""

    def codegen(context, builder, signature, args):
        return make_array(signature.args[0])(context, builder, args[0]).data

    return types.CPointer(a.dtype)(a), codegen


@intrinsic
def ptr_add(typingctx, p, i):
    """``p + i`` (elements) for a ``CPointer`` ``p`` and an integer ``i``."""

    def codegen(context, builder, signature, args):
        return builder.gep(args[0], [args[1]])

    return p(p, i), codegen


@intrinsic
def as_int64(typingctx, p):
    """A float64 pointer ``p`` read as int64 (the integer header of the model state)."""
    target = types.CPointer(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64).as_pointer())

    return target(p), codegen
