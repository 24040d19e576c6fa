"""Jobs: the Cartesian product U x I x variant x realisation, with content-derived ids and seeds.

A job's seed comes from ``numpy.random.SeedSequence(base_seed, spawn_key=key)`` with
``key = (realisation,)`` under common random numbers, else ``(realisation, speed_key(U),
intensity_key(I))`` (speeds in mm/s, intensities in millionths). The integer handed to the
simulation is the first 64-bit word of that sequence's state, shifted right by one bit (a
non-negative int64). Its id is a hash of the campaign fingerprint, U, I, the realisation and the
seed (and, for a variant other than ``default``, the variant's name and fingerprint in place of
the campaign's). The seed does not depend on the variant: realisation k sees the same wind under
every variant, so a difference between variants is the model's, not the sampling's. Neither
depends on the other jobs, the order of the axes, or the number of workers: adding a wind speed, an
intensity, realisations or a variant leaves every existing job, and its stored result, valid.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ._canonical import content_hash
from ._schema import DEFAULT_VARIANT, Campaign, WindAxes, intensity_key, speed_key


@dataclass(frozen=True)
class Job:
    """One simulation of a campaign: a wind realisation at (U [m/s], I [-]) under a variant."""

    job_id: str
    wind_speed_mps: float
    turbulence_intensity: float
    realisation: int
    seed: int
    variant: str = DEFAULT_VARIANT


def job_seed(axes: WindAxes, wind_speed_mps: float, turbulence_intensity: float,
             realisation: int) -> int:
    """The seed of one job (see the module docstring)."""
    if axes.common_random_numbers:
        key: tuple[int, ...] = (realisation,)
    else:
        key = (realisation, speed_key(wind_speed_mps), intensity_key(turbulence_intensity))
    ss = np.random.SeedSequence(axes.base_seed, spawn_key=key)
    return int(ss.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def job_id(fingerprint: str, wind_speed_mps: float, turbulence_intensity: float,
           realisation: int, seed: int, variant: str = DEFAULT_VARIANT) -> str:
    """16 hex digits of the hash of what the job is (``fingerprint``: the variant's)."""
    content = {
        "fingerprint": fingerprint,
        "wind_speed_mps": float(wind_speed_mps),
        "turbulence_intensity": float(turbulence_intensity),
        "realisation": int(realisation),
        "seed": int(seed),
    }
    if variant != DEFAULT_VARIANT:
        content["variant"] = variant
    return content_hash(content, length=16)


def expand_axes(
    axes: WindAxes, fingerprint: str, variants: tuple[tuple[str, str], ...] = ()
) -> list[Job]:
    """Every job of ``axes`` under each ``(name, fingerprint)`` of ``variants`` (default: the
    ``default`` variant with ``fingerprint``), realisation-major (an interrupted campaign has its
    realisations spread evenly over the (U, I, variant) grid)."""
    variants = variants or ((DEFAULT_VARIANT, fingerprint),)
    jobs = []
    for r in range(axes.realisations):
        for name, fp in variants:
            for u in axes.mean_speeds:
                for i in axes.turbulence_intensities:
                    seed = job_seed(axes, u, i, r)
                    jobs.append(Job(job_id(fp, u, i, r, seed, name), u, i, r, seed, name))
    return jobs


def campaign_variants(campaign: Campaign) -> tuple[tuple[str, str], ...]:
    """``(name, fingerprint)`` of every variant of ``campaign``, the default first."""
    return tuple((v.name, v.fingerprint) for v in campaign.variants) or (
        (DEFAULT_VARIANT, campaign.fingerprint),)


def expand_jobs(campaign: Campaign, variants: Sequence[str] = ()) -> list[Job]:
    """Every job of ``campaign`` (see :func:`expand_axes`); with ``variants``, only the jobs of
    those variants (e.g. one just added to the file), in the same order. An unknown name raises
    :class:`ConfigError` naming the variants there are."""
    jobs = expand_axes(campaign.axes, campaign.fingerprint, campaign_variants(campaign))
    if not variants:
        return jobs
    unknown = [v for v in variants if v not in campaign.variant_names]
    if unknown:
        raise ConfigError(f"no variant {', '.join(map(repr, unknown))} in this campaign; its "
                          f"variants are {', '.join(campaign.variant_names)}", key="--variant")
    return [j for j in jobs if j.variant in set(variants)]
