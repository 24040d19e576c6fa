"""Validity of the verdict rules on synthetic outcome streams (docs/report.md, "Validity of the
verdict rules").

For every case: the share of wrong verdicts, the mean and 95th percentile of the realisations
used, and the share decided, for the sequential rule and for "peeking" at the fixed-n rule at the
same looks (and the fixed-n rule at the maximum only, the campaign as run without stopping).
Then the projection of jobs per cell and for the paper's 10-cell study.

    nice .venv/bin/python benchmarks/study_sequential_validity.py            # 10,000 per case
    nice .venv/bin/python benchmarks/study_sequential_validity.py --reps 2000
    nice .venv/bin/python benchmarks/study_sequential_validity.py --misspecified   # wrong family
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pantowind.assessment import AssessmentSettings
from pantowind.assessment._validity import RULES, bernoulli_study, parametric_study

BERNOULLI_P = (0.0, 0.01, 0.03, 0.05, 0.08, 0.15, 0.5)
PARAMETRIC_P = (1e-4, 0.01, 0.03, 0.05, 0.08, 0.15)
DISTRIBUTIONS = ("normal", "gumbel", "lognormal")
#: The paper's study: 2 U x 5 I cells; measured rate of the full line on 2 cores
#: (docs/performance.md: 1.59 jobs/min).
CELLS = 10
JOBS_PER_MIN = 1.59


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=10_000)
    ap.add_argument("--min", type=int, default=10, dest="lo")
    ap.add_argument("--max", type=int, default=200, dest="hi")
    ap.add_argument("--misspecified", action="store_true",
                    help="only the normal rule on skewed (lognormal, Gumbel) streams")
    args = ap.parse_args()
    s = AssessmentSettings()
    if args.misspecified:
        _misspecified(args, s)
        return
    t0 = time.perf_counter()
    print(f"allowed share {s.verdict_allowed_share:g}, level {s.verdict_confidence_level:g}, "
          f"min {args.lo}, max {args.hi}, {args.reps} replications per case\n")
    print("| stream | true exceedance p | rule | wrong verdicts | 'acceptable' | "
          "'not acceptable' | mean n used | 95th pct n |")
    print("|---|---|---|---|---|---|---|---|")
    stops: dict[tuple[str, float], np.ndarray] = {}
    worst: dict[str, float] = {}
    for p in BERNOULLI_P:
        for rule in RULES:
            r = bernoulli_study(p, args.reps, rule, s, args.lo, args.hi, seed=7)
            _line("Bernoulli (binomial rule)", p, rule, r.summary())
            if rule == "sequential":
                stops["binomial", p] = r.n_used
                worst["binomial"] = max(worst.get("binomial", 0.0), _worst(r, s))
    for dist in DISTRIBUTIONS:
        for p in PARAMETRIC_P:
            for rule in RULES:
                r = parametric_study(dist, p, args.reps, rule, s, args.lo, args.hi, seed=7)
                _line(f"{dist} (parametric, {dist})", p, rule, r.summary())
                if rule == "sequential":
                    stops[dist, p] = r.n_used
                    worst[dist] = max(worst.get(dist, 0.0), _worst(r, s))
    print("\nlargest wrong-verdict share of the sequential rules (at p = a: the larger of "
          "'acceptable' and 'not acceptable'): "
          + ", ".join(f"{k} {v:.4f}" for k, v in worst.items())
          + f" (allowed {1 - s.verdict_confidence_level:g})")
    _projection(stops)
    print(f"\n{time.perf_counter() - t0:.0f} s wall")


def _misspecified(args, s: AssessmentSettings) -> None:
    """The normal family used on lognormal (sigma 0.3 on the log scale, skew 0.95) and Gumbel
    (skew 1.14) streams: what the distribution check leaves of the error."""
    print(f"normal family on skewed streams, {args.reps} replications per case\n")
    print("| stream | true exceedance p | rule | wrong verdicts | 'acceptable' | "
          "'not acceptable' | mean n used | 95th pct n |")
    print("|---|---|---|---|---|---|---|---|")
    for dist in ("lognormal", "gumbel"):
        for p in (0.01, 0.05, 0.08):
            for rule in ("sequential", "fixed at max"):
                r = parametric_study(dist, p, args.reps, rule, s, args.lo, args.hi, seed=7,
                                     family="normal")
                _line(f"{dist} (parametric, normal)", p, rule, r.summary())


def _worst(r, s: AssessmentSettings) -> float:
    """The wrong share, and at p = allowed share also the 'acceptable' share (the limit of the
    error of 'acceptable' from above)."""
    m = r.summary()
    return max(m["wrong"], m["acceptable"] if r.p_true == s.verdict_allowed_share else 0.0)


def _line(stream: str, p: float, rule: str, m: dict) -> None:
    print(f"| {stream} | {p:g} | {rule} | {m['wrong']:.4f} | {m['acceptable']:.4f} | "
          f"{m['not_acceptable']:.4f} | {m['mean_n']:.1f} | {m['p95_n']:.0f} |")


def _projection(stops: dict) -> None:
    """A cell stops when its four criteria are all decided: its realisations are the largest of
    four stopping points, drawn (independently) from the measured ones of the scenario."""
    rng = np.random.default_rng(0)
    print("\nProjection: realisations per cell (4 criteria, each drawn from the measured stopping "
          f"points), and the paper's {CELLS} cells at {JOBS_PER_MIN} jobs/min on 2 cores")
    print("| scenario | rule | mean n per cell | jobs, 10 cells | wall time |")
    print("|---|---|---|---|---|")
    scenarios = [
        ("every criterion far from its limit (p = 0 / 1e-4)", 0.0, 1e-4),
        ("every criterion at p = 0.01", 0.01, 0.01),
        ("three far, one clearly violated (p = 0.15)", None, None),
        ("one criterion at its limit (p = 0.05)", 0.05, 0.05),
    ]
    for label, pb, pp in scenarios:
        for rule, key in (("binomial", lambda p: ("binomial", p)),
                          ("parametric (normal)", lambda p: ("normal", p))):
            if pb is None:
                far = stops[key(0.0 if rule == "binomial" else 1e-4)]
                draws = [rng.choice(far, 20000) for _ in range(3)]
                draws.append(rng.choice(stops[key(0.15)], 20000))
            else:
                p0 = pb if rule == "binomial" else pp
                first = stops[key(p0)]
                far = stops[key(0.0 if rule == "binomial" else 1e-4)]
                draws = [rng.choice(first, 20000)] + [
                    rng.choice(far if "one criterion" in label else first, 20000)
                    for _ in range(3)]
            n_cell = np.max(draws, axis=0).mean()
            jobs = CELLS * n_cell
            print(f"| {label} | {rule} | {n_cell:.1f} | {jobs:.0f} | "
                  f"{jobs / JOBS_PER_MIN / 60:.1f} h |")


if __name__ == "__main__":
    main()
