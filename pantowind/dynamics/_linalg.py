"""Linear solvers of the time integration: the factorised effective matrix.

Two Cholesky factorisations of a sparse symmetric positive definite matrix, both with
``solve(b)`` and ``bandwidth``:

* :class:`BandCholesky`: LAPACK ``dpbtrf``/``dpbtrs`` on the upper band storage;
* :class:`SkylineCholesky`: the numba envelope (skyline) kernels of ``_kernels.py``, which read only
  the profile inside the band.

:func:`choose_solver` picks one for a matrix ("auto": the skyline unless the envelope nearly fills
the band, docs/dynamics.md "Linear solver"), :func:`factorise` builds it.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack

from ..errors import SimulationError
from . import _kernels as kern
from ._settings import LINEAR_SOLVERS  # noqa: F401 - the values of linear_solver

#: "auto" takes the band solver when the envelope fills at least this share of the band.
ENVELOPE_FILL_FOR_BAND = 0.95


def _csr_to_upper_band(a: sp.csr_matrix) -> np.ndarray:
    """Upper band storage (kd + 1, n) of a symmetric matrix (LAPACK 'U' layout)."""
    coo = sp.triu(a).tocoo()
    kd = int(np.max(coo.col - coo.row)) if coo.nnz else 0
    ab = np.zeros((kd + 1, a.shape[0]))
    ab[kd + coo.row - coo.col, coo.col] = coo.data
    return ab


class BandCholesky:
    """Factorised symmetric positive definite matrix in band storage (LAPACK dpbtrf/dpbtrs)."""

    def __init__(self, a: sp.spmatrix):
        ab = _csr_to_upper_band(sp.csr_matrix(a))
        self.bandwidth = ab.shape[0] - 1
        self.factor, info = lapack.dpbtrf(np.asfortranarray(ab), lower=0, overwrite_ab=1)
        if info != 0:
            raise SimulationError(
                f"effective matrix is not positive definite (dpbtrf info={info}); check the "
                "catenary's supports and the time step"
            )

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``A^-1 b`` for ``b`` (n,) or (n, k)."""
        x, info = lapack.dpbtrs(self.factor, b, lower=0)
        if info != 0:  # pragma: no cover - only on invalid arguments
            raise SimulationError(f"band solve failed (dpbtrs info={info})")
        return x


class SkylineCholesky:
    """Factorised SPD matrix in envelope (skyline) storage, numba kernels.

    Reads only the profile inside the band: on chengdu-chongqing (39k free DOF, half-bandwidth 65)
    the envelope is 28 % of the band, and a solve reads that much less memory than LAPACK's
    ``dpbtrs`` (see docs/dynamics.md for the measured choice).
    """

    def __init__(self, a: sp.spmatrix):
        low = sp.tril(sp.csr_matrix(a)).tocsr()
        low.sort_indices()
        n = low.shape[0]
        starts = low.indices[low.indptr[:-1]]
        first = np.minimum(starts, np.arange(n)).astype(np.int64)
        lengths = np.arange(n) - first + 1
        ptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(lengths, out=ptr[1:])
        vals = np.zeros(ptr[-1])
        rows = np.repeat(np.arange(n), np.diff(low.indptr))
        vals[ptr[rows] + low.indices - first[rows]] = low.data
        info = kern.skyline_factor(first, ptr, vals)
        if info != 0:
            raise SimulationError(
                f"effective matrix is not positive definite (pivot {info}); check the "
                "catenary's supports and the time step"
            )
        self.first, self.ptr, self.vals = first, ptr, vals
        coo = sp.triu(a).tocoo()
        self.bandwidth = int(np.max(coo.col - coo.row)) if coo.nnz else 0
        self.envelope = int(ptr[-1])

    @classmethod
    def from_factor(cls, first: np.ndarray, ptr: np.ndarray, vals: np.ndarray,
                    bandwidth: int) -> SkylineCholesky:
        """A factor already computed in the profile ``first``/``ptr`` (``skyline_factor``)."""
        self = cls.__new__(cls)
        self.first, self.ptr, self.vals = first, ptr, vals
        self.bandwidth = int(bandwidth)
        self.envelope = int(ptr[-1])
        return self

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``A^-1 b`` for ``b`` (n,) or (n, k)."""
        if b.ndim == 1:
            x = np.empty_like(b)
            kern.skyline_solve(self.first, self.ptr, self.vals, b, x)
            return x
        out = np.empty_like(b)
        for j in range(b.shape[1]):
            col = np.ascontiguousarray(b[:, j])
            kern.skyline_solve(self.first, self.ptr, self.vals, col, col)
            out[:, j] = col
        return out


def choose_solver(a: sp.csr_matrix, requested: str) -> str:
    """"band" or "skyline" for the symmetric matrix ``a``: ``requested`` unless it is "auto";
    "auto" takes the skyline unless the envelope fills ``ENVELOPE_FILL_FOR_BAND`` of the band
    (chengdu-chongqing: envelope 28 % of the band, skyline 0.94 ms vs band 5.2 ms per solve;
    benchmark-simple: 81 %, skyline 0.13 ms vs band 0.23 ms; benchmarks/bench_kernels.py)."""
    if requested in ("band", "skyline"):
        return requested
    low = sp.tril(a).tocsr()
    low.sort_indices()
    n = low.shape[0]
    first = np.minimum(low.indices[low.indptr[:-1]], np.arange(n))
    envelope = float(np.sum(np.arange(n) - first + 1))
    coo = low.tocoo()
    kd = int(np.max(coo.row - coo.col)) if coo.nnz else 0
    return "skyline" if envelope < ENVELOPE_FILL_FOR_BAND * n * (kd + 1) else "band"


def factorise(a: sp.spmatrix, method: str) -> BandCholesky | SkylineCholesky:
    """The factor of ``a`` with ``method`` ("band": LAPACK, "skyline": numba envelope)."""
    return SkylineCholesky(a) if method == "skyline" else BandCholesky(a)
