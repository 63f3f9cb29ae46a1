"""Morton (Z-order) keys of grid cells: bit interleaving, and every point's key in one pass.

A cell (ix, iy, iz) gets the key whose bits interleave those of its three
indices (x lowest). Keys of the cells inside any aligned cube of ``2**k``
cells an edge share all but their low ``3 k`` bits, which is what makes a
sorted array of fine keys a grid of every coarser level at once.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from llvmlite import binding as llvm
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

MAX_BITS = 21  # per axis: 63-bit Morton keys


@nb.njit(cache=True, inline="always")
def _spread(v):
    """The low 21 bits of ``v`` moved to every third bit (bit b to bit 3 b)."""
    v = v & 0x1FFFFF
    v = (v | (v << 32)) & 0x1F00000000FFFF
    v = (v | (v << 16)) & 0x1F0000FF0000FF
    v = (v | (v << 8)) & 0x100F00F00F00F00F
    v = (v | (v << 4)) & 0x10C30C30C30C30C3
    v = (v | (v << 2)) & 0x1249249249249249
    return v


@nb.njit(cache=True, inline="always")
def _compact(v):
    """The inverse of :func:`_spread`: every third bit of ``v`` gathered into the low 21."""
    v = v & 0x1249249249249249
    v = (v ^ (v >> 2)) & 0x10C30C30C30C30C3
    v = (v ^ (v >> 4)) & 0x100F00F00F00F00F
    v = (v ^ (v >> 8)) & 0x1F0000FF0000FF
    v = (v ^ (v >> 16)) & 0x1F00000000FFFF
    v = (v ^ (v >> 32)) & 0x1FFFFF
    return v


@nb.njit(cache=True, inline="always")
def morton(ix, iy, iz):
    """Morton key of cell (ix, iy, iz): the bits of the three indices interleaved, x lowest.

    Parameters
    ----------
    ix, iy, iz : int
        Cell indices, each in 0 .. 2**21 - 1.

    Returns
    -------
    key : int
        The 63-bit key.

    Examples
    --------
    >>> morton(1, 0, 0), morton(0, 1, 0), morton(0, 0, 1), morton(3, 3, 3)
    (1, 2, 4, 63)
    """
    return _spread(np.int64(ix)) | (_spread(np.int64(iy)) << 1) | (_spread(np.int64(iz)) << 2)


@nb.njit(cache=True, inline="always")
def demorton(key):
    """The cell indices (ix, iy, iz) of a Morton key: the inverse of :func:`morton`.

    Parameters
    ----------
    key : int
        A Morton key.

    Returns
    -------
    ix, iy, iz : int
        The cell indices.

    Examples
    --------
    >>> demorton(morton(5, 17, 2))
    (5, 17, 2)
    """
    return _compact(key), _compact(key >> 1), _compact(key >> 2)


@nb.njit(cache=True, inline="always")
def _cell_key(xyz, i, origin, inv):
    return morton(np.int64((xyz[i, 0] - origin[0]) * inv), np.int64((xyz[i, 1] - origin[1]) * inv),
                  np.int64((xyz[i, 2] - origin[2]) * inv))


@nb.njit(cache=True, parallel=True)
def _pack_cells(xyz, origin, fine, shift, bits, out):
    """Each point's key without its low ``shift`` bits, with the point index in the low ``bits`` (0: none)."""
    inv = 1.0 / fine
    for i in nb.prange(xyz.shape[0]):
        out[i] = ((_cell_key(xyz, i, origin, inv) >> shift) << bits) | (i * np.int64(bits > 0))


@intrinsic
def _pdep(typingctx, src, mask):
    """BMI2's parallel bit deposit: the low bits of ``src`` spread to the set bits of ``mask``."""
    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [ir.IntType(64), ir.IntType(64)])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.x86.bmi.pdep.64")
        return builder.call(fn, args)
    return types.int64(types.int64, types.int64), codegen


def _has_fast_pdep() -> bool:
    """Whether numba compiles for this CPU and the CPU deposits bits in one instruction (BMI2;
    AMD before Zen 3 runs it in microcode, hundreds of cycles)."""
    if nb.config.CPU_NAME not in (None, "host"):
        return False
    name = llvm.get_host_cpu_name()
    return bool(llvm.get_host_cpu_features().get("bmi2", False)) and not name.startswith(
        ("znver1", "znver2", "bdver", "btver"))


FAST_PDEP = _has_fast_pdep()
_AXIS_BITS = 0x1249249249249249     # every third bit: where one axis goes in a Morton key


@nb.njit(cache=True, parallel=True)
def _pack_cells_pdep(xyz, origin, fine, shift, bits, out):
    """:func:`_pack_cells` with the Morton key from three bit deposits (one instruction an axis)."""
    inv = 1.0 / fine
    m = np.int64(_AXIS_BITS)
    for i in nb.prange(xyz.shape[0]):
        key = (_pdep(np.int64((xyz[i, 0] - origin[0]) * inv), m)
               | (_pdep(np.int64((xyz[i, 1] - origin[1]) * inv), m) << 1)
               | (_pdep(np.int64((xyz[i, 2] - origin[2]) * inv), m) << 2))
        out[i] = ((key >> shift) << bits) | (i * np.int64(bits > 0))


def pack_cells(xyz, origin, fine, shift, bits, out):
    """Each point's Morton key, shifted and packed with the point's index, into ``out``.

    Parameters
    ----------
    xyz : (n, 3) float64 array
        Point coordinates.
    origin : (3,) float64 array
        Corner of cell (0, 0, 0); every point lies above it.
    fine : float
        Cell edge.
    shift : int
        Low key bits dropped.
    bits : int
        Low bits of each value that hold the point's index (0: none).
    out : (n,) int64 array
        Receives ``(key >> shift) << bits | index``.

    Returns
    -------
    None
        The values are written into ``out``.

    Examples
    --------
    >>> import numpy as np
    >>> xyz = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [0.5, 0.5, 1.5]])
    >>> out = np.empty(3, np.int64)
    >>> pack_cells(xyz, np.zeros(3), 1.0, 0, 2, out)
    >>> (out >> 2).tolist(), (out & 3).tolist()
    ([0, 1, 4], [0, 1, 2])
    """
    (_pack_cells_pdep if FAST_PDEP else _pack_cells)(xyz, origin, fine, shift, bits, out)


# _spread of 0..7
_SPREAD3 = np.array([0, 1, 8, 9, 64, 65, 72, 73], dtype=np.int64)
