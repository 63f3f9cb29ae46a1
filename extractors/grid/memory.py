"""Fresh arrays whose pages are mapped without page faults in the hot loops.

A fresh array's pages are mapped by the kernel on their first write, one
fault a page. These helpers allocate through numba's allocator and map the
pages ahead of the parallel loops that write them, on a thread that runs
while numpy sorts.
"""

from __future__ import annotations

import ctypes
import mmap

import numba as nb
import numpy as np


@nb.njit(cache=True)
def empty(shape, dtype):
    """``np.empty`` from numba's allocator, which asks for no transparent huge pages.

    numpy advises transparent huge pages for arrays of 4 MB and more. Where
    another program has fragmented memory, the kernel compacts it on the first
    touch of each huge page, which costs more system time than the faults of
    plain pages.

    Parameters
    ----------
    shape : int or tuple of int
        Shape of the array.
    dtype : numpy dtype
        Its element type (a numpy scalar type such as ``np.float32``).

    Returns
    -------
    out : ndarray
        An uninitialised C-ordered array.

    Examples
    --------
    >>> import numpy as np
    >>> empty((2, 3), np.float32).shape
    (2, 3)
    """
    return np.empty(shape, dtype)


@nb.njit(cache=True)
def zeros(shape, dtype):
    """``np.zeros`` from numba's allocator (see :func:`empty`).

    Parameters
    ----------
    shape : int or tuple of int
        Shape of the array.
    dtype : numpy dtype
        Its element type (a numpy scalar type such as ``np.bool_``).

    Returns
    -------
    out : ndarray
        A C-ordered array of zeros.

    Examples
    --------
    >>> import numpy as np
    >>> zeros(3, np.bool_)
    array([False, False, False])
    """
    return np.zeros(shape, dtype)


@nb.njit(cache=True, nogil=True)
def _touch_pages(a):
    """Write a byte on every 4 KB page of ``a``: the kernel maps them now."""
    for i in range(0, a.shape[0], 4096):
        a[i] = 0


# madvise(2) advice that maps a range for writing in one call (Linux 5.14 and later)
MADV_POPULATE_WRITE = 23
try:
    _libc = ctypes.CDLL(None, use_errno=True)
    _libc.madvise.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
except (OSError, AttributeError):
    _libc = None


def map_now(arrays) -> None:
    """Map every page of fresh arrays now, so that their first writes do not fault.

    One ``madvise(MADV_POPULATE_WRITE)`` an array where the kernel has it
    (fewer kernel entries than a write per page), else a write per page. The
    mapping runs without the GIL, so a thread can do it while numpy sorts.

    Parameters
    ----------
    arrays : iterable of C-contiguous ndarrays
        The arrays to map. Their contents are not kept: a byte a page may be zeroed.

    Returns
    -------
    None
        The arrays are mapped in place.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.empty(100_000)
    >>> map_now([a])
    >>> map_now([a.reshape(1000, 100).T])
    Traceback (most recent call last):
    ...
    ValueError: only contiguous arrays can be mapped in place
    """
    page = mmap.PAGESIZE
    for a in arrays:
        if not a.flags.c_contiguous:
            raise ValueError("only contiguous arrays can be mapped in place")
        flat = a.reshape(-1).view(np.uint8)
        if flat.size == 0:
            continue
        start = -(-flat.ctypes.data // page) * page
        stop = (flat.ctypes.data + flat.size) // page * page
        if _libc is not None and stop > start and _libc.madvise(start, stop - start, MADV_POPULATE_WRITE) == 0:
            if start > flat.ctypes.data:
                flat[0] = 0     # the partial first page
            continue
        _touch_pages(flat)
