"""Eigenvalues and the smallest eigenvector of symmetric 3x3 matrices (the PCA of a neighbourhood).

A neighbourhood's covariance has the surface normal as the eigenvector of its
smallest eigenvalue. Both solvers find that eigenvalue as the smallest root of
the characteristic cubic, by Newton's method from 0, and the eigenvector as
the longest cross product of two rows of ``A - lambda I``:
:func:`_eig3_batch` for many matrices at once (vectorised across them), and
:func:`_eig3` for the few the batch flags.
"""

from __future__ import annotations

import math

import numba as nb

# Newton steps from 0 in :func:`_eig3_batch`; a surface's smallest root converges in 3 to 5
# (test_batched_eigen_solver_matches_the_single_one: surfaces are solved in the batch).
NEWTON_STEPS = 8


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _char_poly(a00, a01, a02, a11, a12, a22):
    """c2, c1, c0 of the characteristic polynomial l^3 - c2 l^2 + c1 l - c0 of the matrix."""
    c2 = a00 + a11 + a22
    c1 = a00 * a11 - a01 * a01 + a00 * a22 - a02 * a02 + a11 * a22 - a12 * a12
    c0 = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02)
    return c2, c1, c0


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _row_crosses(a00, a01, a02, a11, a12, a22, lmin):
    """The cross products of rows 0 x 1, 0 x 2 and 1 x 2 of (A - lmin I), each followed by its
    squared length: every one of them is parallel to the eigenvector of ``lmin``.

    One flat tuple: :func:`_eig3` runs inside numba's parallel loops, whose
    array analysis fails on nested tuples.
    """
    r0x = a00 - lmin
    r1y = a11 - lmin
    r2z = a22 - lmin
    e0x = a01 * a12 - a02 * r1y
    e0y = a02 * a01 - r0x * a12
    e0z = r0x * r1y - a01 * a01
    e1x = a01 * r2z - a02 * a12
    e1y = a02 * a02 - r0x * r2z
    e1z = r0x * a12 - a01 * a02
    e2x = r1y * r2z - a12 * a12
    e2y = a12 * a02 - a01 * r2z
    e2z = a01 * a12 - r1y * a02
    d0 = e0x * e0x + e0y * e0y + e0z * e0z
    d1 = e1x * e1x + e1y * e1y + e1z * e1z
    d2 = e2x * e2x + e2y * e2y + e2z * e2z
    return e0x, e0y, e0z, d0, e1x, e1y, e1z, d1, e2x, e2y, e2z, d2


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _newton_smallest(c2, c1, c0):
    """The smallest root of the characteristic cubic by Newton's method from 0, and whether it
    converged: on [0, lmin] the cubic is concave and increasing, so the steps rise
    monotonically to lmin, in a few steps when lmin is well apart (a surface); cheaper than
    the trigonometric form's acos and cos."""
    lmin = 0.0
    for _ in range(24):
        dp = (3.0 * lmin - 2.0 * c2) * lmin + c1
        if dp <= 0.0:
            return lmin, False
        step = (((lmin - c2) * lmin + c1) * lmin - c0) / dp
        lmin -= step
        if abs(step) <= 1e-13 * c2:
            return lmin, True
    return lmin, False


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _closed_form(a00, a01, a02, a11, a12, a22, c2):
    """The three eigenvalues (ascending) by the closed trigonometric form, for nearly repeated
    smallest roots (an isotropic blob), and whether all three are equal."""
    q = c2 / 3.0
    b00 = a00 - q
    b11 = a11 - q
    b22 = a22 - q
    p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)
    p = math.sqrt(p2 / 6.0)
    if p < 1e-300:
        return q, q, q, True
    d00 = b00 / p
    d11 = b11 / p
    d22 = b22 / p
    d01 = a01 / p
    d02 = a02 / p
    d12 = a12 / p
    det = (d00 * (d11 * d22 - d12 * d12) - d01 * (d01 * d22 - d12 * d02) + d02 * (d01 * d12 - d11 * d02))
    r = min(max(det / 2.0, -1.0), 1.0)
    phi = math.acos(r) / 3.0
    lmax = q + 2.0 * p * math.cos(phi)
    lmin = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    return lmin, 3.0 * q - lmax - lmin, lmax, False


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _eig3(a00, a01, a02, a11, a12, a22):
    """Eigenvalues (ascending) of a symmetric 3x3 matrix and the unit eigenvector of the smallest."""
    scale = max(abs(a00), abs(a01), abs(a02), abs(a11), abs(a12), abs(a22))
    if scale <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 1.0
    a00 /= scale
    a01 /= scale
    a02 /= scale
    a11 /= scale
    a12 /= scale
    a22 /= scale
    c2, c1, c0 = _char_poly(a00, a01, a02, a11, a12, a22)
    lmin, converged = _newton_smallest(c2, c1, c0)
    if converged:
        # the other two from their sum and product
        ssum = c2 - lmin
        prod = c1 - lmin * ssum
        disc = math.sqrt(max(ssum * ssum - 4.0 * prod, 0.0))
        lmax = 0.5 * (ssum + disc)
        lmid = 0.5 * (ssum - disc)
    else:
        lmin, lmid, lmax, equal = _closed_form(a00, a01, a02, a11, a12, a22, c2)
        if equal:
            return lmin * scale, lmid * scale, lmax * scale, 0.0, 0.0, 1.0
    # eigenvector of lmin: the longest cross product of two rows of (A - lmin I)
    e0x, e0y, e0z, d0, e1x, e1y, e1z, d1, e2x, e2y, e2z, d2 = _row_crosses(a00, a01, a02, a11, a12, a22, lmin)
    if d0 >= d1 and d0 >= d2:
        nx, ny, nz, d = e0x, e0y, e0z, d0
    elif d1 >= d2:
        nx, ny, nz, d = e1x, e1y, e1z, d1
    else:
        nx, ny, nz, d = e2x, e2y, e2z, d2
    if d <= 0.0:
        return lmin * scale, lmid * scale, lmax * scale, 0.0, 0.0, 1.0
    inv = 1.0 / math.sqrt(d)
    return lmin * scale, lmid * scale, lmax * scale, nx * inv, ny * inv, nz * inv


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _scaled(a00, a01, a02, a11, a12, a22):
    """The matrix divided by its largest absolute entry (times its reciprocal: no division per
    entry), and that entry; selects instead of branches."""
    m1 = abs(a00) if abs(a00) > abs(a01) else abs(a01)
    m2 = abs(a02) if abs(a02) > abs(a11) else abs(a11)
    m3 = abs(a12) if abs(a12) > abs(a22) else abs(a22)
    scale = m1 if m1 > m2 else m2
    scale = scale if scale > m3 else m3
    inv = 1.0 / (scale + 1e-300)
    return a00 * inv, a01 * inv, a02 * inv, a11 * inv, a12 * inv, a22 * inv, scale


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _newton_fixed(c2, c1, c0):
    """:func:`_newton_smallest` with a fixed number of steps and selects instead of branches (a
    step where the slope is not positive stays put); the root, the last step and the last slope."""
    lmin = 0.0
    step = 1.0
    dp = 1.0
    for _ in range(NEWTON_STEPS):
        dp = (3.0 * lmin - 2.0 * c2) * lmin + c1
        f = ((lmin - c2) * lmin + c1) * lmin - c0
        step = f / (dp if dp > 0.0 else 1.0)
        step = step if dp > 0.0 else 0.0
        lmin -= step
    return lmin, step, dp


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _longest(e0, e1, e2):
    """The longest of three vectors, each (x, y, z, squared length), by selects."""
    e0x, e0y, e0z, d0 = e0
    e1x, e1y, e1z, d1 = e1
    e2x, e2y, e2z, d2 = e2
    first = d0 >= d1
    nx = e0x if first else e1x
    ny = e0y if first else e1y
    nz = e0z if first else e1z
    d = d0 if first else d1
    third = d2 > d
    nx = e2x if third else nx
    ny = e2y if third else ny
    nz = e2z if third else nz
    d = d2 if third else d
    return nx, ny, nz, d


@nb.njit(cache=True, error_model="numpy", fastmath=True)
def _eig3_batch(cov, n, out, bad):
    """:func:`_eig3` for ``n`` matrices at once, written so that LLVM vectorises across them.

    ``cov`` rows are a00, a01, a02, a11, a12, a22; ``out`` rows receive the three
    eigenvalues and the unit eigenvector of the smallest. A fixed number of
    Newton steps and selects instead of branches let one SIMD lane handle each
    matrix, several times faster than :func:`_eig3` one at a time; ``bad``
    flags the few whose smallest root did not converge, for :func:`_eig3`.
    """
    # the rows as arrays of their own: the loop then reads and writes each contiguously
    c00, c01, c02, c11, c12, c22 = cov[0], cov[1], cov[2], cov[3], cov[4], cov[5]
    l0, l1, l2, v0, v1, v2 = out[0], out[1], out[2], out[3], out[4], out[5]
    for t in range(n):
        a00, a01, a02, a11, a12, a22, scale = _scaled(c00[t], c01[t], c02[t], c11[t], c12[t], c22[t])
        c2, c1, c0 = _char_poly(a00, a01, a02, a11, a12, a22)
        lmin, step, dp = _newton_fixed(c2, c1, c0)
        ssum = c2 - lmin
        prod = c1 - lmin * ssum
        dd = ssum * ssum - 4.0 * prod
        disc = math.sqrt(dd if dd > 0.0 else 0.0)
        e0x, e0y, e0z, d0, e1x, e1y, e1z, d1, e2x, e2y, e2z, d2 = _row_crosses(a00, a01, a02, a11, a12, a22, lmin)
        nx, ny, nz, d = _longest((e0x, e0y, e0z, d0), (e1x, e1y, e1z, d1), (e2x, e2y, e2z, d2))
        s = 1.0 / math.sqrt(d + 1e-300)
        v0[t] = nx * s
        v1[t] = ny * s
        v2[t] = nz * s
        l0[t] = lmin * scale
        l1[t] = 0.5 * (ssum - disc) * scale
        l2[t] = 0.5 * (ssum + disc) * scale
        ok = (dp > 0.0) & (abs(step) <= 1e-10 * c2) & (d > 1e-200)
        bad[t] = not ok
