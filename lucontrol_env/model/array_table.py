"""Arrays that compiled code reads without reference counts, and the table that carries them.

Numba counts references to every array view it makes; the counts are atomic, so threads sharing
the tables would fight over them, and passing a dozen arrays into a compiled call costs more than
a small step computes. ``borrow`` gives the same array without a reference count;
``ArrayTable`` carries many float64 arrays into a compiled call as one small int64 array of
``(address, n0, n1, n2)`` rows, turned back into arrays by ``view1``, ``view2``,
``view3``. Both are safe while the owners outlive the compiled call, which their users
guarantee: the arrays are arguments of the call, or are held by the ArrayTable the call reads.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

import numpy as np
from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def _borrow(typingctx, arr):
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, signature, args):
        src = context.make_array(arr)(context, builder, value=args[0])
        dst = context.make_array(arr)(context, builder)
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        dst.parent = cgutils.get_null_value(dst.parent.type)
        dst.nitems = src.nitems
        dst.itemsize = src.itemsize
        dst.data = src.data
        dst.shape = src.shape
        dst.strides = src.strides
        return dst._getvalue()

    return arr(arr), codegen


#: ``borrow(arr)`` in compiled code: the same array without a reference count, valid while the
#: caller's ``arr`` is alive.
borrow = cast(Callable[[np.ndarray], np.ndarray], _borrow)


@intrinsic
def _pointer_intrinsic(typingctx, address):
    if not isinstance(address, types.Integer):
        return None
    sig = types.CPointer(types.float64)(address)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return sig, codegen


_float64_pointer = cast(Callable[[int], Any], _pointer_intrinsic)


class ArrayTable:
    """Addresses and shapes of float64 arrays a compiled call reads, holding the arrays alive.

    ``table`` is an int64 array of rows ``(address, n0, n1, n2)``; ``view1``, ``view2``,
    ``view3`` turn a row back into an array inside compiled code. Passing one small int64
    array costs the Python-to-compiled call far less than passing the arrays themselves.

    A copy or an unpickled table points at its own (copied) arrays: the addresses are never
    copied, they are taken again from the arrays.
    """

    def __init__(self, n_slots: int) -> None:
        self.table = np.zeros((n_slots, 4), dtype=np.int64)
        self._arrays: list[np.ndarray | None] = [None] * n_slots

    def set(self, slot: int, array: np.ndarray) -> None:
        """Point ``slot`` at ``array`` (float64, C-contiguous, 1 to 3 dimensions, kept alive)."""
        if not (
            isinstance(array, np.ndarray)
            and array.dtype == np.float64
            and array.flags.c_contiguous
            and 1 <= array.ndim <= 3
        ):
            raise ValueError("an ArrayTable holds C-contiguous float64 arrays of 1 to 3 dimensions")
        self._arrays[slot] = array
        row = self.table[slot]
        row[:] = 0
        row[0] = array.__array_interface__["data"][0]
        row[1 : 1 + array.ndim] = array.shape

    def get(self, slot: int) -> np.ndarray | None:
        """The array held at ``slot``."""
        return self._arrays[slot]

    def __getstate__(self) -> dict[str, Any]:
        return {"arrays": self._arrays}

    def __setstate__(self, state: dict[str, Any]) -> None:
        arrays = state["arrays"]
        self.__init__(len(arrays))  # type: ignore[misc]
        for slot, array in enumerate(arrays):
            if array is not None:
                self.set(slot, array)


# One explicit signature each: callers pass literal slot numbers, which would otherwise compile one
# specialisation per slot.
@njit("float64[::1](int64[:, ::1], int64)", cache=True)
def view1(t: np.ndarray, slot: int) -> np.ndarray:
    """The 1-D array of an ``ArrayTable`` slot."""
    return carray(_float64_pointer(t[slot, 0]), (t[slot, 1],))


@njit("float64[:, ::1](int64[:, ::1], int64)", cache=True)
def view2(t: np.ndarray, slot: int) -> np.ndarray:
    """The 2-D array of an ``ArrayTable`` slot."""
    return carray(_float64_pointer(t[slot, 0]), (t[slot, 1], t[slot, 2]))


@njit("float64[:, :, ::1](int64[:, ::1], int64)", cache=True)
def view3(t: np.ndarray, slot: int) -> np.ndarray:
    """The 3-D array of an ``ArrayTable`` slot."""
    return carray(_float64_pointer(t[slot, 0]), (t[slot, 1], t[slot, 2], t[slot, 3]))
