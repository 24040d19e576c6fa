"""Davenport's peak factor (Davenport 1964, "Note on the distribution of the largest value of a
random function with application to gust loading", Proc. ICE 28)."""

from __future__ import annotations

import numpy as np

EULER_GAMMA = 0.5772156649015329


def davenport_peak_factor(crossing_rate_hz: np.ndarray | float, duration: float) -> np.ndarray:
    """Expected largest value of a stationary Gaussian process over ``duration`` [s], in standard
    deviations above its mean: ``g = sqrt(2 ln(nu T)) + gamma / sqrt(2 ln(nu T))`` with ``nu`` the
    mean up-crossing rate [Hz] (``sigma_xdot / (2 pi sigma_x)``) and ``gamma`` Euler's constant.
    The asymptotic formula holds for ``nu T`` well above 1; ``2 ln(nu T)`` is floored at 1 (g =
    1.58) where fewer than ~2 crossings are expected."""
    a = np.maximum(2.0 * np.log(np.maximum(np.asarray(crossing_rate_hz, float) * duration,
                                           1e-300)), 1.0)
    return np.sqrt(a) + EULER_GAMMA / np.sqrt(a)
