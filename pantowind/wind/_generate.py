"""The field generator: spectral representation with FFT synthesis, three factorisation methods.

A realisation is, per component c and frequency f_k = k / T (k = 1..K, f = 0 skipped),
``c_j(f_k) = sqrt(S_c(f_k) df) * (G(f_k) Z(f_k))_j`` with ``G G^T`` the coherence matrix of the
points and ``Z`` unit complex noise (random phases or Gaussian), and the time series
``x_j(t_n) = sqrt(2) Re sum_k c_j(f_k) exp(2 pi i f_k t_n)`` over the periodic record of length T,
synthesised by an inverse real FFT. The window [0, duration] of that record is returned.

Methods for G: ``direct`` (Cholesky of the N x N coherence matrix per frequency, any points),
``markov`` (separable coherence on a line grid: Kronecker product of the along-track first-order
Markov factor, a two-term recursion, and the small vertical factor; O(N) per frequency, exactly
the Cholesky factor of the same matrix in x-major order) and ``circulant`` (any coherence on an
equally spaced line: block-circulant embedding, O(N log N) per frequency, exact where the
embedding is non-negative definite, checked).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.fft

from ..errors import ConfigError, Problem
from . import _kernels
from ._grid import LineGrid, PointSet
from ._settings import COMPONENTS, WindSettings, line_field_problems
from ._spectra import coherence, coherence_distance, frequencies, target_spectrum

BLOCK = 64  # x positions (or points) per noise stream: fixed, so realisations never depend on it
FREQ_BLOCK = 32  # frequencies per circulant batch and noise stream: fixed, like BLOCK
CIRCULANT_REL_TOL = 1e-9
CIRCULANT_PADDING = (1, 2, 4, 8)  # embedding sizes tried, in multiples of 2 (nx - 1)
_STREAM_MARKOV, _STREAM_CIRCULANT = 1, 2


@dataclass
class WindField:
    """One realisation of the turbulent fluctuations on a grid.

    Attributes:
        grid: the LineGrid (or PointSet) the field lives on.
        time: (nt,) sample times [s], ``t0 + dt * arange(nt)`` with t0 = 0.
        velocity: (3, n_points, nt) float32 fluctuations [m/s] of (u, v, w): u along the mean
            wind (global +y), v across it (global x), w vertical (global z). Point order is the
            grid's (layer-major for a LineGrid: point ``layer * nx + ix``). float32 halves the
            memory; the values carry ~7 significant digits, far below the sampling scatter.
        mean_speed [m/s], turbulence_intensity [-], seed_entropy, seed_spawn_key: the inputs.
        settings: the WindSettings used; method: the factorisation actually used.
    """

    grid: Any
    time: np.ndarray
    velocity: np.ndarray
    mean_speed: float
    turbulence_intensity: float
    settings: WindSettings
    seed_entropy: int
    seed_spawn_key: tuple
    method: str

    @property
    def points(self) -> np.ndarray:
        """(n_points, 3) point coordinates [m]."""
        return self.grid.points

    @property
    def t0(self) -> float:
        return float(self.time[0])

    @property
    def dt(self) -> float:
        return self.settings.time_step

    @property
    def x(self) -> np.ndarray:
        """(nx,) along-track positions of a LineGrid [m]."""
        return self.grid.x

    @property
    def x0(self) -> float:
        return self.grid.x_start

    @property
    def dx(self) -> float:
        return self.grid.spacing

    @property
    def layer_names(self) -> tuple[str, ...]:
        return self.grid.layer_names

    def layer(self, layer: int | str) -> np.ndarray:
        """(3, nx, nt) view of one layer of a LineGrid field (u, v, w; x increasing)."""
        i = self.grid.layer_index(layer)
        nx = self.grid.nx
        return self.velocity[:, i * nx:(i + 1) * nx, :]

    def sample(self, x: float, layer: int | str, t: float) -> np.ndarray:
        """(3,) fluctuation (u, v, w) [m/s] at position x [m] on ``layer`` at time t [s],
        interpolated linearly in x and t (the numba kernel ``sample_layer`` does the same)."""
        if not (self.grid.x_start <= x <= self.grid.x_end and self.t0 <= t <= self.time[-1]):
            raise ValueError(f"(x, t) = ({x}, {t}) outside the field: x in [{self.grid.x_start}, "
                             f"{self.grid.x_end}] m, t in [{self.t0}, {self.time[-1]}] s")
        out = np.empty(3)
        _kernels.sample_layer(self.layer(layer), self.x0, self.dx, self.t0, self.dt, float(x),
                              float(t), out)
        return out


# ---------------------------------------------------------------------------------------------
def generate_field(
    grid: LineGrid | PointSet,
    mean_speed: float,
    turbulence_intensity: float,
    seed: int | np.random.SeedSequence,
    settings: WindSettings | None = None,
) -> WindField:
    """One realisation of the (u, v, w) fluctuations on ``grid``.

    A pure function of its arguments: the same arguments give bitwise the same field in any
    process and with any number of threads (the noise streams are keyed by the seed, the
    component and a fixed block index; FFTs and kernels run single-threaded in a fixed order).

    Args:
        grid: a LineGrid (methods markov, circulant, direct) or a PointSet (direct only).
        mean_speed: 10-min mean wind speed U [m/s], > 0.
        turbulence_intensity: I = sigma_u / U, in (0, 1).
        seed: int >= 0 or numpy.random.SeedSequence.
        settings: WindSettings (defaults if None); ``settings.duration`` is the window returned.

    Raises:
        ConfigError: bad speed, intensity, seed, settings, or a grid too coarse for the highest
            frequency (spacing > U / (2 max_frequency)).
    """
    settings = WindSettings() if settings is None else settings
    method = _check_inputs(grid, mean_speed, turbulence_intensity, seed, settings)
    entropy, key = _seed_key(seed, mean_speed, turbulence_intensity, settings)
    mean_speed = float(mean_speed)
    turbulence_intensity = float(turbulence_intensity)

    nt = settings.n_record
    nw = nt if settings.duration is None else int(math.ceil(settings.duration / settings.time_step
                                                            - 1e-9)) + 1
    freqs = frequencies(settings)
    df = settings.frequency_step
    velocity = np.empty((3, grid.n_points, nw), dtype=np.float32)
    for ic, comp in enumerate(COMPONENTS):
        # x_n = sqrt(2) Re sum_k c_k e^{...} = irfft(C)_n with C_k = nt / sqrt(2) c_k.
        amp = np.sqrt(target_spectrum(comp, freqs, mean_speed, turbulence_intensity, settings)
                      * df) * (nt / math.sqrt(2.0))
        comp_key = key + (ic,)
        if method == "markov":
            _markov_component(grid, comp, freqs, amp, mean_speed, settings, entropy, comp_key,
                              nt, velocity[ic])
        elif method == "circulant":
            _circulant_component(grid, comp, freqs, amp, mean_speed, settings, entropy, comp_key,
                                 nt, velocity[ic])
        else:
            _direct_component(grid, comp, freqs, amp, mean_speed, settings, entropy, comp_key,
                              nt, velocity[ic])
    time = settings.time_step * np.arange(nw)
    return WindField(grid, time, velocity, mean_speed, turbulence_intensity, settings, entropy,
                     tuple(key), method)


def resolve_method(grid: LineGrid | PointSet, settings: WindSettings) -> str:
    """The factorisation ``generate_field`` uses for ``grid`` with ``settings``."""
    if settings.method != "auto":
        return settings.method
    if not isinstance(grid, LineGrid):
        return "direct"
    return "markov" if settings.coherence == "separable" else "circulant"


def _check_inputs(grid: Any, mean_speed: Any, ti: Any, seed: Any, settings: WindSettings) -> str:
    problems = list(settings.problems())
    if not _finite(mean_speed) or not mean_speed > 0:
        problems.append(Problem("", "mean_speed", f"expected a positive mean wind speed [m/s], got "
                                f"{mean_speed!r}"))
    if not _finite(ti) or not 0 < ti < 1:
        problems.append(Problem("", "turbulence_intensity", f"expected a turbulence intensity in "
                                f"(0, 1), got {ti!r}"))
    if not isinstance(seed, np.random.SeedSequence) and not (
        isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0
    ):
        problems.append(Problem("", "seed", f"expected an int >= 0 or a numpy.random.SeedSequence, "
                                f"got {seed!r}"))
    if not isinstance(grid, LineGrid | PointSet):
        problems.append(Problem("", "grid", f"expected a LineGrid or a PointSet, got "
                                f"{type(grid).__name__}"))
        raise ConfigError(problems)
    method = resolve_method(grid, settings)
    if method in ("markov", "circulant") and not isinstance(grid, LineGrid):
        problems.append(Problem("", "wind.method", f"method {method!r} needs a LineGrid; use "
                                "'direct' for a general point set"))
    if method == "markov" and settings.coherence != "separable" and not isinstance(grid, LineGrid):
        problems.append(Problem("", "wind.method", "method 'markov' is exact only for coherence = "
                                "'separable'; use 'circulant' or 'direct' for 'davenport'"))
    if isinstance(grid, LineGrid) and not problems:
        problems.extend(Problem("", key, message) for key, message in
                        line_field_problems(settings, mean_speed, grid.spacing))
    if problems:
        raise ConfigError(problems)
    return method


def _finite(v: Any) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool) \
        and math.isfinite(float(v))


def _float_words(v: float) -> tuple[int, int]:
    bits = struct.unpack("<Q", struct.pack("<d", float(v)))[0]
    return bits >> 32, bits & 0xFFFFFFFF


def _seed_key(seed: Any, mean_speed: float, ti: float, settings: WindSettings):
    if isinstance(seed, np.random.SeedSequence):
        entropy, key = seed.entropy, tuple(int(k) for k in seed.spawn_key)
    else:
        entropy, key = int(seed), ()
    if not settings.common_random_numbers:
        key = key + _float_words(mean_speed) + _float_words(ti)
    return entropy, key


def _rng(entropy: Any, key: tuple) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy, spawn_key=key)))


def _draw_noise(rng: np.random.Generator, shape: tuple[int, ...], gaussian: bool) -> np.ndarray:
    """Unit complex noise of ``shape`` (last axis frequency), from one stream."""
    n = int(np.prod(shape))
    if gaussian:
        return _kernels.complex_from_normals(rng.standard_normal((n, 2))).reshape(shape)
    raw = rng.bit_generator.random_raw((n + 3) // 4)
    return _kernels.phases_from_raw(raw, n, _kernels.PHASE_COS, _kernels.PHASE_SIN).reshape(shape)


def _synthesise(spec_block: np.ndarray, amp: np.ndarray, nt: int, nw: int) -> np.ndarray:
    """Time series (..., nw) of the window from unit-scaled coefficients (..., K)."""
    k = spec_block.shape[-1]
    full = np.zeros(spec_block.shape[:-1] + (nt // 2 + 1,), dtype=np.complex128)
    full[..., 1:k + 1] = spec_block * amp
    return scipy.fft.irfft(full, n=nt, axis=-1, workers=1)[..., :nw]


def _vertical_factors(grid: LineGrid, comp: str, freqs: np.ndarray, mean_speed: float,
                      settings: WindSettings) -> np.ndarray:
    """(K, nl, nl) lower factors of the vertical coherence at each frequency."""
    z = grid.layer_heights
    cz = settings.decay_vertical(comp) * np.abs(z[:, None] - z[None, :])
    mats = np.exp(-freqs[:, None, None] * cz[None] / mean_speed)
    return _psd_factor(mats)


def _psd_factor(mats: np.ndarray) -> np.ndarray:
    """Lower Cholesky factors of a stack of correlation matrices; semi-definite ones (coincident
    points) by a tolerant Cholesky in NumPy."""
    try:
        return np.linalg.cholesky(mats)
    except np.linalg.LinAlgError:
        out = np.zeros_like(mats)
        for i, a in enumerate(mats):
            out[i] = _tolerant_cholesky(a)
        return out


def _tolerant_cholesky(a: np.ndarray) -> np.ndarray:
    n = a.shape[0]
    g = np.zeros_like(a)
    tol = 1e-10 * float(np.max(np.diag(a)))
    for j in range(n):
        d = a[j, j] - g[j, :j] @ g[j, :j]
        if d < -tol:
            raise ConfigError("coherence matrix is not positive semi-definite",
                              key="wind.coherence")
        if d <= tol:
            continue
        g[j, j] = math.sqrt(d)
        g[j + 1:, j] = (a[j + 1:, j] - g[j + 1:, :j] @ g[j, :j]) / g[j, j]
    return g


# --------------------------------------------------------------------------------- markov
def _markov_component(grid: LineGrid, comp: str, freqs: np.ndarray, amp: np.ndarray,
                      mean_speed: float, settings: WindSettings, entropy: Any, key: tuple,
                      nt: int, out: np.ndarray) -> None:
    nx, nl, nk = grid.nx, grid.n_layers, freqs.size
    nw = out.shape[-1]
    lz = _vertical_factors(grid, comp, freqs, mean_speed, settings)
    rho_row = np.exp(-freqs * settings.decay_along_track(comp) * grid.spacing / mean_speed)
    gaussian = settings.amplitudes == "gaussian"
    state = np.zeros((nl, nk), dtype=np.complex128)
    # float32 synthesis: the field is stored as float32 anyway, and it halves the FFT work
    half = np.zeros((BLOCK, nl, nt // 2 + 1), dtype=np.complex64)  # bins 0 and > K stay zero
    rho = np.ascontiguousarray(np.broadcast_to(rho_row, (BLOCK, nk)))
    srho = np.sqrt(np.maximum(0.0, 1.0 - rho * rho))
    lz_t = np.ascontiguousarray(np.transpose(lz, (1, 2, 0)))
    for ib, ix0 in enumerate(range(0, nx, BLOCK)):
        nb = min(BLOCK, nx - ix0)
        z = _draw_noise(_rng(entropy, key + (_STREAM_MARKOV, ib)), (nb, nl, nk), gaussian)
        _kernels.markov_block(z, lz_t, rho[:nb], srho[:nb], state, ix0 > 0, amp, half[:nb])
        series = scipy.fft.irfft(half[:nb], n=nt, axis=-1, workers=1)[..., :nw]  # (nb, nl, nw)
        for a in range(nl):
            out[a * nx + ix0:a * nx + ix0 + nb, :] = series[:, a, :]


# --------------------------------------------------------------------------------- direct
def _direct_noise(grid: Any, nk: int, gaussian: bool, entropy: Any, key: tuple) -> np.ndarray:
    """(n_points, K) noise in the generator's internal order (x-major for a LineGrid), drawn from
    the same streams as the markov method, so both give the same field for separable coherence."""
    if isinstance(grid, LineGrid):
        nx, nl = grid.nx, grid.n_layers
    else:
        nx, nl = grid.n_points, 1
    blocks = []
    for ib, ix0 in enumerate(range(0, nx, BLOCK)):
        nb = min(BLOCK, nx - ix0)
        blocks.append(_draw_noise(_rng(entropy, key + (_STREAM_MARKOV, ib)), (nb, nl, nk),
                                  gaussian))
    return np.concatenate(blocks, axis=0).reshape(nx * nl, nk)


def _internal_points(grid: Any) -> tuple[np.ndarray, np.ndarray]:
    """Points in internal order and the map internal -> storage index."""
    pts = grid.points
    if isinstance(grid, LineGrid):
        nx, nl = grid.nx, grid.n_layers
        ix, il = np.meshgrid(np.arange(nx), np.arange(nl), indexing="ij")
        storage = (il * nx + ix).ravel()  # internal i = ix * nl + il
        return pts[storage], storage
    return pts, np.arange(pts.shape[0])


def direct_coherence_matrix(points: np.ndarray, comp: str, frequency: float, mean_speed: float,
                            settings: WindSettings) -> np.ndarray:
    """(N, N) coherence matrix of ``comp`` between ``points`` (x along track, z height)."""
    dx = points[:, None, 0] - points[None, :, 0]
    dz = points[:, None, 2] - points[None, :, 2]
    return coherence(comp, frequency, dx, dz, mean_speed, settings)


def _direct_component(grid: Any, comp: str, freqs: np.ndarray, amp: np.ndarray, mean_speed: float,
                      settings: WindSettings, entropy: Any, key: tuple, nt: int,
                      out: np.ndarray) -> None:
    pts, storage = _internal_points(grid)
    nk = freqs.size
    z = _direct_noise(grid, nk, settings.amplitudes == "gaussian", entropy, key)
    coef = np.empty_like(z)
    for k, f in enumerate(freqs):
        g = _psd_factor(direct_coherence_matrix(pts, comp, f, mean_speed, settings)[None])[0]
        coef[:, k] = g @ z[:, k]
    nw = out.shape[-1]
    for i0 in range(0, coef.shape[0], 4 * BLOCK):
        sl = slice(i0, min(i0 + 4 * BLOCK, coef.shape[0]))
        out[storage[sl], :] = _synthesise(coef[sl], amp, nt, nw)


# --------------------------------------------------------------------------------- circulant
def _circulant_component(grid: LineGrid, comp: str, freqs: np.ndarray, amp: np.ndarray,
                         mean_speed: float, settings: WindSettings, entropy: Any, key: tuple,
                         nt: int, out: np.ndarray) -> None:
    nx, nl = grid.nx, grid.n_layers
    coef = None
    for pad in CIRCULANT_PADDING:
        m = scipy.fft.next_fast_len(max(2 * pad * (nx - 1), 2), real=True)
        m += m % 2
        coef, failure = _circulant_coefficients(grid, comp, freqs, mean_speed, settings, entropy,
                                                key, m)
        if failure is None:
            break
    if failure is not None:
        f_bad, m_bad = failure
        raise ConfigError(
            f"the block-circulant embedding of the {settings.coherence!r} coherence of component "
            f"{comp} is not non-negative definite at f = {f_bad:.4g} Hz (wavenumber {m_bad} of "
            f"{m}, embedding padded up to {CIRCULANT_PADDING[-1]}x); the circulant method is not "
            f"exact for this grid ({nx} points along the track): use method = 'direct', or "
            f"coherence = 'separable' (method 'markov')", key="wind.method")
    nw = out.shape[-1]
    half = np.zeros((4 * BLOCK, nt // 2 + 1), dtype=np.complex64)
    nk = freqs.size
    for a in range(nl):
        for ix0 in range(0, nx, 4 * BLOCK):
            nb = min(4 * BLOCK, nx - ix0)
            half[:nb, 1:nk + 1] = coef[a, ix0:ix0 + nb] * amp
            out[a * nx + ix0:a * nx + ix0 + nb, :] = scipy.fft.irfft(
                half[:nb], n=nt, axis=-1, workers=1)[:, :nw]


def _circulant_coefficients(grid: LineGrid, comp: str, freqs: np.ndarray, mean_speed: float,
                            settings: WindSettings, entropy: Any, key: tuple, m: int):
    """Unit-variance correlated coefficients (nl, nx, K) by embedding in a circulant of size m;
    (coef, None) or (None, (f, wavenumber)) where the embedding is not non-negative definite."""
    nx, nl, nk = grid.nx, grid.n_layers, freqs.size
    d = np.arange(m // 2 + 1) * grid.spacing  # distances 0..m/2 of the even, periodic embedding
    pairs = [(a, b) for a in range(nl) for b in range(a, nl)]
    pair_index = np.zeros((nl, nl), dtype=np.int64)
    for p, (a, b) in enumerate(pairs):
        pair_index[a, b] = pair_index[b, a] = p
    dz = np.array([grid.layer_heights[a] - grid.layer_heights[b] for a, b in pairs])
    gaussian = settings.amplitudes == "gaussian"
    dist = coherence_distance(comp, d[None, :], dz[:, None], settings)  # (P, m/2 + 1)
    df = settings.frequency_step
    coef = np.empty((nl, nx, nk), dtype=np.complex64)
    gam = np.empty((FREQ_BLOCK,) + dist.shape)
    for fb, k0 in enumerate(range(0, nk, FREQ_BLOCK)):
        f = freqs[k0:k0 + FREQ_BLOCK]
        _kernels.exp_decay_powers(dist, float(f[0]), df, mean_speed, f.size, gam)
        # eigenvalues of the even circulant sequence c_0..c_{m/2}..c_1: a DCT-I of its half
        lam = scipy.fft.dct(gam[:f.size], type=1, axis=-1, workers=1)
        z = _draw_noise(_rng(entropy, key + (_STREAM_CIRCULANT, fb)), (f.size, m, nl), gaussian)
        gz = np.empty_like(z)
        status, bad_f, bad_m = _kernels.circulant_factor_apply(lam, pair_index, z,
                                                              CIRCULANT_REL_TOL, gz)
        if status:
            return None, (float(f[bad_f]), int(bad_m))
        y = scipy.fft.ifft(gz, axis=1, workers=1)[:, :nx, :] * math.sqrt(m)  # (kb, nx, nl)
        coef[:, :, k0:k0 + f.size] = np.transpose(y, (2, 1, 0))
    return coef, None
