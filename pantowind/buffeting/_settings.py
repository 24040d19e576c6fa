"""Settings of the frequency-domain buffeting model (:class:`BuffetingSettings`)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError


@dataclass(frozen=True)
class BuffetingSettings:
    """Numerical choices of the buffeting solution (docs/buffeting.md, "Convergence").

    mode_cutoff_hz : modes of the catenary up to this frequency [Hz] form the basis; the run
        doubles it until the criterion below holds (None: twice the wind's ``max_frequency``).
    tolerance : the basis and the spectral grid are converged when halving them changes no RMS
        displacement of the contact wire by more than this fraction of the largest one [-].
    spectrum_points : log-spaced frequencies between the wind's lowest and highest frequency at
        which the modal load cross-spectra are evaluated (linear in between) [-].
    max_modes : refuse a basis larger than this (memory: the state-space matrices are
        (2 n)^2 complex) [-].
    sampled_field : false: the wind's target spectra (the physical wind); true: the spectra of
        the time-domain field as the loads see it, sampled every ``time_step`` of the wind
        settings and interpolated linearly in time (each spectrum times ``sinc^4(f dt)``), for
        comparisons with time-domain runs.
    """

    mode_cutoff_hz: float | None = None
    tolerance: float = 0.01
    spectrum_points: int = 48
    max_modes: int = 3000
    sampled_field: bool = False

    def __post_init__(self) -> None:
        if self.mode_cutoff_hz is not None and not self.mode_cutoff_hz > 0:
            raise ConfigError(f"mode_cutoff_hz must be > 0, got {self.mode_cutoff_hz!r}",
                              key="buffeting.mode_cutoff_hz")
        if not 0 < self.tolerance < 1:
            raise ConfigError(f"tolerance must be in (0, 1), got {self.tolerance!r}",
                              key="buffeting.tolerance")
        if int(self.spectrum_points) < 8:
            raise ConfigError(f"spectrum_points must be >= 8, got {self.spectrum_points!r}",
                              key="buffeting.spectrum_points")
        if int(self.max_modes) < 1:
            raise ConfigError(f"max_modes must be >= 1, got {self.max_modes!r}",
                              key="buffeting.max_modes")
