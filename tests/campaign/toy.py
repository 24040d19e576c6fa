"""A cheap deterministic job executor for the campaign tests (selected with the environment
variable ``PANTOWIND_CAMPAIGN_EXECUTOR=tests.campaign.toy:ToyExecutor``).

A damped single-degree-of-freedom "pantograph head" driven by a quasi-steady gust force: the gust
is a seeded white-noise stream scaled by ``I U``, the force ``c (U + u)^2``, the response a
central-difference recursion. Everything is a pure function of the seed, so
results can be compared bit for bit between runs, worker counts and backends.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pantowind.config import TableReader
from pantowind.dynamics.result import RunResult
from pantowind.errors import ConfigError, SimulationError


@dataclass(frozen=True)
class ToyConfig:
    natural_frequency_hz: float
    damping_ratio: float
    static_force_N: float
    stiffness_N_per_m: float
    force_coefficient: float  # N s^2/m^2
    train_speed: float  # m/s
    duration: float  # s
    time_step: float  # s
    record_interval: float  # s
    sleep_s: float
    diverge_speeds: tuple[float, ...]
    nan_speeds: tuple[float, ...]
    stat_max_N: float
    mutate_prepared: bool = False
    prepare_fails: bool = False
    statistics_fail_speeds: tuple[float, ...] = ()
    crash_speeds: tuple[float, ...] = ()
    crash_after_s: float | None = None  # how long a crashing job sleeps (default: sleep_s)
    ignore_sigterm: bool = False
    decision_t: float = 40.0
    assessment_settings: object = None  # AssessmentSettings for AssessedToyExecutor


@dataclass(frozen=True)
class ToyDecision:
    n_used: int
    stop_reason: str

    @property
    def decided(self) -> bool:
        return self.stop_reason != "running"


#: Directory in which every job touches ``<seed>.<pid>`` when it starts (tests only).
TRACE_ENV = "PANTOWIND_TOY_TRACE_DIR"


def lfilter(b, a, x):
    """Direct-form recursion y[n] = sum b[k] x[n-k] - sum a[k] y[n-k] (a[0] = 1), plain Python
    (scipy.signal takes seconds to import; the tests start many processes)."""
    b = [float(v) for v in b]
    a = [float(v) for v in a]
    xs = [float(v) for v in x]
    y = [0.0] * len(xs)
    for n in range(len(xs)):
        acc = 0.0
        for k, bk in enumerate(b):
            if n - k >= 0:
                acc += bk * xs[n - k]
        for k in range(1, len(a)):
            if n - k >= 0:
                acc -= a[k] * y[n - k]
        y[n] = acc
    return np.array(y)


class ToyExecutor:
    def read_tables(self, root: TableReader, wind: TableReader) -> ToyConfig:
        model = root.table("model")
        sim = root.table("simulation")
        record = root.table("record", required=False)
        assessment = root.table("assessment", required=False)
        settings = self.read_assessment(assessment)
        zeta = model.number("damping_ratio", default=0.05, positive=True, exclusive_maximum=1.0)
        dt = sim.number("time_step", default=0.002, positive=True)
        interval = record.number("interval", default=0.01, positive=True)
        if isinstance(dt, float) and isinstance(interval, float) and dt > 0 and interval > 0:
            ratio = interval / dt
            record.check("interval", abs(ratio - round(ratio)) < 1e-9 and ratio >= 1,
                         f"expected a multiple of simulation.time_step ({dt}), got {interval}")
        return ToyConfig(
            natural_frequency_hz=model.number("natural_frequency_hz", positive=True),
            damping_ratio=zeta,
            static_force_N=model.number("static_force_N", default=150.0, positive=True),
            stiffness_N_per_m=model.number("stiffness_N_per_m", default=8000.0, positive=True),
            force_coefficient=model.number("force_coefficient", default=0.05, nonnegative=True),
            train_speed=model.number("train_speed_kmh", default=300.0, positive=True) / 3.6,
            duration=sim.number("duration", default=4.0, positive=True),
            time_step=dt,
            record_interval=interval,
            sleep_s=sim.number("sleep_s", default=0.0, nonnegative=True),
            diverge_speeds=tuple(sim.number_list("diverge_speeds", default=[])),
            nan_speeds=tuple(sim.number_list("nan_speeds", default=[])),
            stat_max_N=assessment.number("stat_max_N", default=350.0, positive=True),
            decision_t=assessment.number("decision_t", default=40.0, positive=True),
            mutate_prepared=sim.boolean("mutate_prepared", default=False),
            prepare_fails=sim.boolean("prepare_fails", default=False),
            statistics_fail_speeds=tuple(assessment.number_list("fail_speeds", default=[])),
            crash_speeds=tuple(sim.number_list("crash_speeds", default=[])),
            crash_after_s=sim.number("crash_after_s", default=None, nonnegative=True),
            ignore_sigterm=sim.boolean("ignore_sigterm", default=False),
            assessment_settings=settings,
        )

    def read_assessment(self, assessment: TableReader):
        """The real assessment settings from ``[assessment]`` (none for the plain toy)."""
        return None

    def describe(self, config: ToyConfig) -> ToyConfig:
        return config

    def prepare(self, config: ToyConfig, mean_wind_speeds: list[float]) -> dict:
        # Stands in for the expensive shared state: the discrete oscillator's coefficients.
        if config.prepare_fails:  # what only building the model can find (e.g. a missing preset)
            raise ConfigError("toy model cannot be built", key="model")
        w = 2 * np.pi * config.natural_frequency_hz
        dt = config.time_step
        c = 2 * config.damping_ratio * w
        den = 1 + c * dt / 2
        a1 = (2 - (w * dt) ** 2) / den
        a2 = -(1 - c * dt / 2) / den
        b = dt**2 / den
        return {"config": config, "a": np.array([1.0, -a1, -a2]), "b": np.array([0.0, b]),
                "speeds": list(mean_wind_speeds), "calls": np.zeros(1)}

    def run(self, prepared: dict, mean_wind_speed: float, turbulence_intensity: float,
            seed: int) -> RunResult:
        cfg: ToyConfig = prepared["config"]
        if cfg.mutate_prepared:
            # a careless physics code that keeps state between runs in the shared object
            prepared["calls"] += 1.0
            prepared["b"] *= 1.0 + 1e-3 * prepared["calls"][0]
        trace = os.environ.get(TRACE_ENV)
        if trace:  # which process started which job (the Dask-cluster test reads it)
            Path(trace, f"{seed}.{os.getpid()}").touch()
        if cfg.ignore_sigterm:  # a worker stuck where SIGTERM does not reach it
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        crashes = mean_wind_speed in cfg.crash_speeds
        sleep_s = cfg.crash_after_s if crashes and cfg.crash_after_s is not None else cfg.sleep_s
        if sleep_s:
            time.sleep(sleep_s)
        if crashes:
            os.kill(os.getpid(), signal.SIGSEGV)  # the worker process dies of a segfault
        if mean_wind_speed in cfg.diverge_speeds:
            raise SimulationError(f"toy oscillator diverged at U = {mean_wind_speed} m/s")
        nt = int(round(cfg.duration / cfg.time_step)) + 1
        t = np.arange(nt) * cfg.time_step
        rng = np.random.default_rng(seed)
        gust = turbulence_intensity * mean_wind_speed * lfilter([0.2], [1.0, -0.8],
                                                                rng.standard_normal(nt))
        wind = mean_wind_speed + gust
        force = cfg.force_coefficient * (wind**2 - mean_wind_speed**2)  # N, fluctuating part
        mass = cfg.stiffness_N_per_m / (2 * np.pi * cfg.natural_frequency_hz) ** 2
        z = lfilter(prepared["b"], prepared["a"], force / mass)
        step = int(round(cfg.record_interval / cfg.time_step))
        keep = slice(0, nt, step)
        z = z[keep][None, :]
        tr = t[keep]
        contact = cfg.static_force_N + cfg.stiffness_N_per_m * z
        if mean_wind_speed in cfg.nan_speeds:
            contact = contact * np.nan
        x = cfg.train_speed * tr[None, :]
        supports = np.array([0.25, 0.5, 0.75]) * cfg.train_speed * cfg.duration
        droppers = np.linspace(0.1, 0.9, 4) * cfg.train_speed * cfg.duration
        length = cfg.train_speed * cfg.duration
        return RunResult(
            time=tr,
            pantograph_x=x,
            contact_force=contact,
            head_z=z,
            upper_frame_z=0.5 * z,
            lower_frame_z=0.25 * z,
            contact_y=0.01 * z,
            wind_at_pantograph=wind[keep][None, :],
            support_x=supports,
            support_uplift=np.array([[0.5], [1.0], [0.5]]) * z,
            dropper_x=droppers,
            dropper_slack_fraction=np.zeros(4),
            evaluation_window=np.array([0.1 * length, 0.9 * length]),
            solver={"n_steps": nt, "wall_time_s": 0.0},
            attrs={"mean_wind_speed": mean_wind_speed,
                   "turbulence_intensity": turbulence_intensity, "seed": seed,
                   "pantographs": ["toy"]},
        )

    def look_schedule(self, min_realisations: int, max_realisations: int) -> tuple[int, ...]:
        """Every second realisation from the minimum, and the maximum."""
        looks = list(range(min_realisations, max_realisations + 1, 2))
        return tuple(looks if looks[-1] == max_realisations else [*looks, max_realisations])

    def decision(self, config: ToyConfig, job_statistics: list[list[dict]], *,
                 min_realisations: int, max_realisations: int) -> ToyDecision:
        """A toy stopping rule on the prefix: decided at the first look n at which the mean
        stat. max of realisations 0..n-1 is more than ``decision_t`` standard errors from the
        limit (a stand-in for the assessment's rule: it depends on the prefix only)."""
        n_done = len(job_statistics)
        for n in self.look_schedule(min_realisations, max_realisations):
            if n > n_done:
                break
            x = np.array([s[0]["stat_max_N"] for s in job_statistics[:n]])
            se = x.std(ddof=1) / np.sqrt(n) if n > 1 else np.inf
            if abs(x.mean() - config.stat_max_N) > config.decision_t * se:
                return ToyDecision(n, "decided")
        if n_done >= max_realisations:
            return ToyDecision(max_realisations, "maximum reached")
        return ToyDecision(n_done, "running")

    def statistics(self, config: ToyConfig, result: RunResult) -> list[dict]:
        if result.attrs["mean_wind_speed"] in config.statistics_fail_speeds:
            raise ValueError("toy statistics: empty evaluation window")
        out = []
        for p in range(result.n_pantographs):
            f = result.contact_force[p][result.window_mask(p)]
            mean, std = float(f.mean()), float(f.std())
            out.append({
                "pantograph": "toy",
                "mean_N": mean,
                "std_N": std,
                "stat_max_N": mean + 3 * std,
                "stat_min_N": mean - 3 * std,
                "actual_max_N": float(f.max()),
                "actual_min_N": float(f.min()),
                "exceeds_stat_max": bool(mean + 3 * std > config.stat_max_N),
                "n_samples": int(f.size),
            })
        return out


class AssessedToyExecutor(ToyExecutor):
    """The toy under the real assessment: ``[assessment]`` also holds the assessment's keys
    (``pantowind.assessment.read_assessment_settings``), the statistics are
    ``pantowind.assessment.run_statistics`` of the toy's run, and the stopping decision and looks
    are ``pantowind.assessment``'s
    (``cell_decision``, ``look_schedule``), so that ``pantowind report`` works on its stores."""

    def read_assessment(self, assessment: TableReader):
        from pantowind.assessment import read_assessment_settings

        return read_assessment_settings(assessment)

    def statistics(self, config: ToyConfig, result: RunResult) -> list[dict]:
        from pantowind.assessment import run_statistics

        return run_statistics(result, config.assessment_settings)

    def look_schedule(self, min_realisations: int, max_realisations: int) -> tuple[int, ...]:
        from pantowind.assessment import look_schedule

        return look_schedule(min_realisations, max_realisations)

    def decision(self, config: ToyConfig, job_statistics: list[list[dict]], *,
                 min_realisations: int, max_realisations: int):
        from pantowind.assessment import cell_decision

        return cell_decision(job_statistics, config.assessment_settings,
                             min_realisations=min_realisations, max_realisations=max_realisations)
