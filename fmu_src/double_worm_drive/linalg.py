"""Small dense linear algebra in pure Python (the FMU runtime has no numpy).

Matrices are lists of row lists.  Sizes here are at most 7 x 7.
"""
from __future__ import annotations

import math


def solve(a: list[list[float]], b: list[float]) -> list[float]:
    """Solve ``a x = b`` by Gaussian elimination with partial pivoting.

    Raises ``ValueError`` if ``a`` is numerically singular.
    """
    n = len(b)
    m = [list(row) + [b[i]] for i, row in enumerate(a)]
    scale = max((abs(v) for row in a for v in row), default=0.0) or 1.0
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        if abs(m[piv][col]) <= 1e-14 * scale:
            raise ValueError("singular linear system")
        m[col], m[piv] = m[piv], m[col]
        pivot = m[col][col]
        for r in range(col + 1, n):
            f = m[r][col] / pivot
            if f:
                row_r, row_c = m[r], m[col]
                for c in range(col, n + 1):
                    row_r[c] -= f * row_c[c]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        s = m[r][n] - sum(m[r][c] * x[c] for c in range(r + 1, n))
        x[r] = s / m[r][r]
    return x


def symmetric_eigenvalues(a: list[list[float]], tol: float = 1e-14, max_sweeps: int = 100) -> list[float]:
    """Eigenvalues of a real symmetric matrix by the cyclic Jacobi method, ascending.

    Golub & Van Loan, *Matrix Computations*, 4th ed., section 8.5.  Converges
    quadratically; stops when the off-diagonal norm is below ``tol`` times
    the Frobenius norm.
    """
    n = len(a)
    m = [list(map(float, row)) for row in a]
    frob = math.sqrt(sum(v * v for row in m for v in row)) or 1.0
    for _ in range(max_sweeps):
        off = math.sqrt(sum(m[i][j] ** 2 for i in range(n) for j in range(n) if i != j))
        if off <= tol * frob:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = m[p][q]
                if abs(apq) <= 1e-300:
                    continue
                theta = (m[q][q] - m[p][p]) / (2.0 * apq)
                t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):
                    akp, akq = m[k][p], m[k][q]
                    m[k][p] = c * akp - s * akq
                    m[k][q] = s * akp + c * akq
                for k in range(n):
                    apk, aqk = m[p][k], m[q][k]
                    m[p][k] = c * apk - s * aqk
                    m[q][k] = s * apk + c * aqk
    return sorted(m[i][i] for i in range(n))
