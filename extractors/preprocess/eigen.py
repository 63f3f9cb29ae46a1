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
    # smallest root of the characteristic polynomial by Newton's method from 0: on [0, lmin]
    # the cubic is concave and increasing, so the steps rise monotonically to lmin, in a
    # few steps when lmin is well apart (a surface); four times cheaper than acos and cos
    c2 = a00 + a11 + a22
    c1 = a00 * a11 - a01 * a01 + a00 * a22 - a02 * a02 + a11 * a22 - a12 * a12
    c0 = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02)
    lmin = 0.0
    converged = False
    for _ in range(24):
        dp = (3.0 * lmin - 2.0 * c2) * lmin + c1
        if dp <= 0.0:
            break
        step = (((lmin - c2) * lmin + c1) * lmin - c0) / dp
        lmin -= step
        if abs(step) <= 1e-13 * c2:
            converged = True
            break
    if converged:
        # the other two from their sum and product
        ssum = c2 - lmin
        prod = c1 - lmin * ssum
        disc = math.sqrt(max(ssum * ssum - 4.0 * prod, 0.0))
        lmax = 0.5 * (ssum + disc)
        lmid = 0.5 * (ssum - disc)
    else:
        # nearly repeated smallest roots (an isotropic blob): the closed trigonometric form
        q = c2 / 3.0
        b00 = a00 - q
        b11 = a11 - q
        b22 = a22 - q
        p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)
        p = math.sqrt(p2 / 6.0)
        if p < 1e-300:
            return q * scale, q * scale, q * scale, 0.0, 0.0, 1.0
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
        lmid = 3.0 * q - lmax - lmin
    # eigenvector of lmin: the largest cross product of two rows of (A - lmin I)
    r0x, r0y, r0z = a00 - lmin, a01, a02
    r1x, r1y, r1z = a01, a11 - lmin, a12
    r2x, r2y, r2z = a02, a12, a22 - lmin
    e0x, e0y, e0z = r0y * r1z - r0z * r1y, r0z * r1x - r0x * r1z, r0x * r1y - r0y * r1x
    e1x, e1y, e1z = r0y * r2z - r0z * r2y, r0z * r2x - r0x * r2z, r0x * r2y - r0y * r2x
    e2x, e2y, e2z = r1y * r2z - r1z * r2y, r1z * r2x - r1x * r2z, r1x * r2y - r1y * r2x
    d0 = e0x * e0x + e0y * e0y + e0z * e0z
    d1 = e1x * e1x + e1y * e1y + e1z * e1z
    d2 = e2x * e2x + e2y * e2y + e2z * e2z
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



# Newton steps from 0 in :func:`_eig3_batch`; a surface's smallest root converges in 3 to 5.
NEWTON_STEPS = 8


@nb.njit(cache=True, error_model="numpy", fastmath=True)
def _eig3_batch(cov, n, out, bad):
    """:func:`_eig3` for ``n`` matrices at once, written so that LLVM vectorises across them.

    ``cov`` rows are a00, a01, a02, a11, a12, a22; ``out`` rows receive the three
    eigenvalues and the unit eigenvector of the smallest. A fixed number of
    Newton steps and selects instead of branches let one SIMD lane handle each
    matrix, several times faster than :func:`_eig3` one at a time; ``bad``
    flags the few whose smallest root did not converge, for :func:`_eig3`.
    """
    c00 = cov[0]
    c01 = cov[1]
    c02 = cov[2]
    c11 = cov[3]
    c12 = cov[4]
    c22 = cov[5]
    l0 = out[0]
    l1 = out[1]
    l2 = out[2]
    v0 = out[3]
    v1 = out[4]
    v2 = out[5]
    for t in range(n):
        a00 = c00[t]
        a01 = c01[t]
        a02 = c02[t]
        a11 = c11[t]
        a12 = c12[t]
        a22 = c22[t]
        m1 = abs(a00) if abs(a00) > abs(a01) else abs(a01)
        m2 = abs(a02) if abs(a02) > abs(a11) else abs(a11)
        m3 = abs(a12) if abs(a12) > abs(a22) else abs(a22)
        scale = m1 if m1 > m2 else m2
        scale = scale if scale > m3 else m3
        inv = 1.0 / (scale + 1e-300)
        a00 *= inv
        a01 *= inv
        a02 *= inv
        a11 *= inv
        a12 *= inv
        a22 *= inv
        c2 = a00 + a11 + a22
        c1 = a00 * a11 - a01 * a01 + a00 * a22 - a02 * a02 + a11 * a22 - a12 * a12
        c0 = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02)
        lmin = 0.0
        step = 1.0
        dp = 1.0
        for _ in range(NEWTON_STEPS):
            dp = (3.0 * lmin - 2.0 * c2) * lmin + c1
            f = ((lmin - c2) * lmin + c1) * lmin - c0
            step = f / (dp if dp > 0.0 else 1.0)
            step = step if dp > 0.0 else 0.0
            lmin -= step
        ssum = c2 - lmin
        prod = c1 - lmin * ssum
        dd = ssum * ssum - 4.0 * prod
        disc = math.sqrt(dd if dd > 0.0 else 0.0)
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
        s = 1.0 / math.sqrt(d + 1e-300)
        v0[t] = nx * s
        v1[t] = ny * s
        v2[t] = nz * s
        l0[t] = lmin * scale
        l1[t] = 0.5 * (ssum - disc) * scale
        l2[t] = 0.5 * (ssum + disc) * scale
        ok = (dp > 0.0) & (abs(step) <= 1e-10 * c2) & (d > 1e-200)
        bad[t] = not ok

