"""Synthetic RunResults and a small in-memory campaign store for the assessment tests."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from pantowind.dynamics.result import RunResult


def make_result(
    contact_force: np.ndarray,
    *,
    dt: float = 1e-3,
    train_speed: float = 100.0,
    window: tuple[float, float] | None = None,
    head_z: np.ndarray | None = None,
    contact_y: np.ndarray | None = None,
    support_x: np.ndarray | None = None,
    support_uplift: np.ndarray | None = None,
    attrs: dict | None = None,
) -> RunResult:
    """A RunResult with the given contact force (n_p, nt) or (nt,); pantographs move at
    ``train_speed`` [m/s] from x = 0 (all at the same x); other series zero unless given."""
    f = np.atleast_2d(np.asarray(contact_force, dtype=float))
    n_p, nt = f.shape
    time = dt * np.arange(nt)
    x = np.tile(train_speed * time, (n_p, 1))
    if window is None:
        window = (0.0, float(x[0, -1]))
    zeros = np.zeros((n_p, nt))
    if support_x is None:
        support_x = np.array([0.5 * (window[0] + window[1])])
    if support_uplift is None:
        support_uplift = np.zeros((support_x.shape[0], nt))
    return RunResult(
        time=time,
        pantograph_x=x,
        contact_force=f,
        head_z=zeros.copy() if head_z is None else np.atleast_2d(head_z).astype(float),
        upper_frame_z=zeros.copy(),
        lower_frame_z=zeros.copy(),
        contact_y=zeros.copy() if contact_y is None else np.atleast_2d(contact_y).astype(float),
        wind_at_pantograph=zeros.copy(),
        support_x=np.asarray(support_x, dtype=float),
        support_uplift=np.asarray(support_uplift, dtype=float),
        dropper_x=np.zeros(0),
        dropper_slack_fraction=np.zeros(0),
        evaluation_window=np.asarray(window, dtype=float),
        attrs=dict(attrs or {"train_speed": train_speed, "record_interval": dt,
                             **flat_wire_references(n_p, float(x[0, -1]))}),
    )


def flat_wire_references(n_p: int, x_end: float, height: float = 5.3,
                         mean_wind_drop: float = 0.0) -> dict:
    """Reference profiles of a level contact wire at ``height`` [m] over [0, x_end] (heads start
    on it): the at-rest uplift is then ``head_z``; the mean-wind wire sits ``mean_wind_drop``
    lower, so that uplift is ``head_z + mean_wind_drop``."""
    x = np.linspace(0.0, max(x_end, 1.0), 3)
    return {
        "head_height_at_start": [height] * n_p,
        "reference_x": x,
        "contact_wire_z_at_rest": np.full(3, height),
        "contact_wire_z_mean_wind": np.full(3, height - mean_wind_drop),
    }


def random_run(
    rng: np.random.Generator,
    mean_force: float,
    sigma_force: float,
    *,
    n_p: int = 1,
    nt: int = 1500,
    dt: float = 2e-3,
    train_speed: float = 105.0,
) -> RunResult:
    """A run whose contact force is a mean plus a few random low-frequency sinusoids."""
    t = dt * np.arange(nt)
    f = np.empty((n_p, nt))
    for p in range(n_p):
        freqs = rng.uniform(0.5, 8.0, 4)
        phases = rng.uniform(0, 2 * np.pi, 4)
        amps = rng.uniform(0.5, 1.0, 4)
        s = (amps[:, None] * np.sin(2 * np.pi * freqs[:, None] * t + phases[:, None])).sum(0)
        f[p] = mean_force + sigma_force * s / s.std()
    f = np.maximum(f, 0.0)
    # loss-of-contact bursts (5 samples each), more of them the larger the spread
    for p in range(n_p):
        for start in rng.integers(0, nt - 5, rng.poisson(max(sigma_force - 30.0, 0.0) / 10.0)):
            f[p, start : start + 5] = 0.0
    x_end = train_speed * t[-1]
    head = rng.uniform(0.05, 0.1) * f / max(mean_force, 1.0)
    return make_result(
        f,
        dt=dt,
        train_speed=train_speed,
        window=(0.1 * x_end, 0.9 * x_end),
        head_z=head,
        contact_y=rng.uniform(0.05, 0.4) * np.sin(2 * np.pi * 0.3 * t) * np.ones((n_p, 1)),
        support_x=np.array([0.3 * x_end, 0.6 * x_end]),
        support_uplift=rng.uniform(0.03, 0.08)
        * np.vstack([np.sin(np.pi * t / t[-1]), np.cos(np.pi * t / t[-1])]),
    )


@dataclass
class FakeCampaign:
    name: str = "fake-campaign"
    assessment: object = None
    stopping: object = None  # a FakeStopping for a sequential campaign
    axes: object = None  # a FakeAxes (its ``realisations`` is the maximum per cell)


@dataclass(frozen=True)
class FakeStopping:
    rule: str = "verdict"
    min_realisations: int = 10


@dataclass(frozen=True)
class FakeAxes:
    realisations: int = 200


def statistics_store(values: dict, *, campaign: FakeCampaign | None = None) -> FakeStore:
    """A store of stored statistics only (no histories): ``values[(U, I)]`` is a list, one per
    realisation, of dicts of criterion statistics (one pantograph); the other statistics are
    filled with plain numbers."""
    from pantowind.assessment import HEAD_UPLIFT_REFERENCES, STATISTIC_KEYS

    rows, stats = [], {}
    for (u, i), per_r in values.items():
        for r, crit_values in enumerate(per_r):
            job_id = f"U{u:g}-I{i:g}-r{r:03d}"
            rows.append(dict(job_id=job_id, wind_speed_mps=u, turbulence_intensity=i,
                             realisation=r, seed=1000 + len(rows), status="done", error=""))
            s = {k: 1.0 for k in STATISTIC_KEYS}
            s.update(crit_values)
            for ref in HEAD_UPLIFT_REFERENCES:
                s[f"max_head_uplift_{ref}_m"] = s["max_head_uplift_m"]
            stats[job_id] = [{"pantograph": 0, **s}]
    return FakeStore(pd.DataFrame(rows), {}, stats, campaign=campaign or FakeCampaign())


@dataclass
class FakeStore:
    """Duck-typed campaign store (the read API of docs/interfaces.md), in memory."""

    jobs_df: pd.DataFrame
    results: dict[str, RunResult]
    statistics: dict[str, list[dict]] = field(default_factory=dict)
    campaign: FakeCampaign = field(default_factory=FakeCampaign)
    fingerprint: str = "0123456789abcdef"
    loads: int = 0

    def jobs(self) -> pd.DataFrame:
        return self.jobs_df.copy()

    def load_result(self, job_id: str) -> RunResult:
        self.loads += 1
        return self.results[job_id]

    def load_statistics(self, job_id: str) -> list[dict]:
        if job_id not in self.statistics:
            raise KeyError(job_id)
        return self.statistics[job_id]


def make_store(
    speeds=(20.0, 30.0),
    intensities=(0.09, 0.17, 0.25),
    n_realisations: int = 6,
    *,
    n_p: int = 1,
    failed: tuple[int, ...] = (),
    missing: tuple[int, ...] = (),
    seed: int = 1,
    nt: int = 1500,
    store_statistics: bool = False,
) -> FakeStore:
    """A store whose force spread grows with U and I (like the paper's Figs. 17-19)."""
    from pantowind.assessment import run_statistics

    rng = np.random.default_rng(seed)
    rows, results, stats = [], {}, {}
    k = 0
    for u in speeds:
        for i in intensities:
            for r in range(n_realisations):
                job_id = f"U{u:g}-I{i:g}-r{r:03d}"
                status, error = "done", ""
                if k in failed:
                    status, error = "failed", "SimulationError: Newton did not converge"
                elif k in missing:
                    status = "missing"
                rows.append(
                    dict(
                        job_id=job_id,
                        wind_speed_mps=u,
                        turbulence_intensity=i,
                        realisation=r,
                        seed=1000 + k,
                        status=status,
                        error=error,
                    )
                )
                if status == "done":
                    sigma = 25.0 + 10.0 * u * i * rng.uniform(0.6, 1.4)
                    res = random_run(rng, 190.0, sigma, n_p=n_p, nt=nt)
                    results[job_id] = res
                    if store_statistics:
                        stats[job_id] = run_statistics(res)
                k += 1
    return FakeStore(pd.DataFrame(rows), results, stats)
