"""The accuracy budget of a faster time-integration route: its statistics against a converged
reference run, beside the error of the default path.

Usage: OPENBLAS_NUM_THREADS=1 nice .venv/bin/python benchmarks/accuracy_budget.py
           --case wind30 [--length 600] [--seeds 1 2 3] [--new default]
           [--new time_step=0.004] [--new KEY=VALUE,KEY=VALUE ...]

For each budget case (``--case``, repeatable; ``all`` runs every one) and seed it runs, one after
the other in this process:

* **reference**: the case converged: ``time_step = 0.5 ms``, ``residual_tolerance = 1e-3 N``,
  ``local_newton = false`` (every Newton iteration global; ``[simulation]``, docs/dynamics.md);
* **default**: the case with its own ``[simulation]`` settings (the package defaults where the
  case file sets none);
* **new** (each ``--new KEY=VALUE[,KEY=VALUE...]``, repeatable): the default path with these
  ``SimulationSettings`` fields changed, the route under test. ``--new default`` runs the
  default path again (a check of the script: every cell must pass, with both differences equal).

It prints one table per case, seed and route: each statistic of
``pantowind.assessment.run_statistics`` (filtered contact force, contact loss, uplifts) for the
reference, the default and the new path,
``|default - ref|``, ``|new - ref|``, the allowance, and ``pass`` where
``|new - ref| <= |default - ref| + allowance``; then the CPU seconds per simulated second of each
path (the solver's own CPU time of the time integration, ``RunResult.solver["cpu_time_s"]``).

Allowances: mean 0.3 N; std, stat. max, stat. min 0.5 % of the reference value; support uplift,
head range, head uplift, lateral deviation 1 mm; contact loss 0.05 percentage points; the actual
max and min, for which no allowance is set, 0 (no further from the reference than the default).

The budget cases:

* ``validation``: the Chengdu-Chongqing validation run (``pantowind validate chengdu-chongqing``),
  no wind, the full line;
* ``wind30``, ``wind20``: the same case under a crosswind of 30 m/s, 25 % and 20 m/s, 9 %, over
  the first ``--length`` m (at least 600 m) of the pantograph's path, seeds ``--seeds``;
* ``simple-gusts``: benchmark-simple at 320 km/h (``pantowind/data/cases/benchmark-simple-320``)
  under 30 m/s, 25 % (slack droppers, contact loss), seeds ``--seeds``.

A new route whose run fails (``SimulationError``) is reported as failed and fails the budget;
the other routes go on. A record interval that is not a multiple of a path's time step is
replaced by every step (said in the output). The reference costs several times the default
path: time a short ``--length`` first.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
import typing
import warnings
from dataclasses import dataclass

from pantowind import assessment, dynamics, validation, wind
from pantowind.errors import SimulationError

#: Settings of the converged reference run.
REFERENCE = {"time_step": 5.0e-4, "residual_tolerance": 1.0e-3, "local_newton": False}

#: (statistic key, label, allowance kind, allowance): kind "abs" in the statistic's unit, "rel"
#: a fraction of |reference|; the unit shown is N, % or mm.
STATISTICS = (
    ("mean_N", "mean", "abs", 0.3),
    ("std_N", "std", "rel", 0.005),
    ("stat_max_N", "stat. max", "rel", 0.005),
    ("stat_min_N", "stat. min", "rel", 0.005),
    ("actual_max_N", "actual max", "abs", 0.0),
    ("actual_min_N", "actual min", "abs", 0.0),
    ("contact_loss_pct", "contact loss", "abs", 0.05),
    ("max_support_uplift_m", "support uplift", "abs", 1e-3),
    ("head_range_m", "head range", "abs", 1e-3),
    ("max_head_uplift_m", "head uplift", "abs", 1e-3),
    ("max_lateral_deviation_m", "lateral dev.", "abs", 1e-3),
)


@dataclass(frozen=True)
class BudgetCase:
    """A budget case: the case file, the wind (mean m/s, intensity) and whether it is cut to
    ``--length`` m of the path."""

    name: str
    case_file: str
    mean_wind_speed: float = 0.0
    turbulence_intensity: float = 0.0
    stretch: bool = False


def _validation_case_file() -> str:
    return str(validation.load_reference("chengdu-chongqing")[0])


CASES = {
    "validation": lambda: BudgetCase("validation", _validation_case_file()),
    "wind30": lambda: BudgetCase("wind30", _validation_case_file(), 30.0, 0.25, True),
    "wind20": lambda: BudgetCase("wind20", _validation_case_file(), 20.0, 0.09, True),
    "simple-gusts": lambda: BudgetCase("simple-gusts", str(dynamics.case_path(
        "benchmark-simple-320")), 30.0, 0.25),
}


def parse_overrides(items: list[str]) -> dict[str, typing.Any]:
    """``KEY=VALUE`` strings -> SimulationSettings fields (value typed after the field: bool
    ``true``/``false``, ``none``, int or float)."""
    names = {f.name for f in dataclasses.fields(dynamics.SimulationSettings)}
    defaults = dynamics.SimulationSettings()
    out = {}
    for item in items:
        key, _, text = item.partition("=")
        if key not in names or not text:
            raise SystemExit(f"--new {item!r}: expected KEY=VALUE with KEY one of "
                             f"{', '.join(sorted(names))}")
        default = getattr(defaults, key)
        low = text.strip().lower()
        if low == "none":
            value = None
        elif isinstance(default, bool):
            value = {"true": True, "false": False}[low]
        elif isinstance(default, int):
            value = int(text)
        elif isinstance(default, str):
            value = text
        else:
            value = float(text)
        out[key] = value
    return out


def with_settings(case: dynamics.Case, overrides: dict, end_x: float | None) -> tuple:
    """``case`` with its simulation settings changed by ``overrides`` (and ``end_x``), and a note
    when the record interval had to become every step."""
    old = case.simulation
    h = overrides.get("time_step", old.time_step)
    ri = overrides.get("record_interval", old.record_interval)
    note = ""
    if ri is not None and not (ri / h >= 1 - 1e-9 and abs(ri / h - round(ri / h)) <= 1e-6 * ri / h):
        note = f"record interval {ri:g} s -> every step ({h:g} s)"
        ri = None
    changes = {**overrides, "record_interval": ri}
    if end_x is not None:
        changes["end_x"] = end_x
    sim = dataclasses.replace(old, **changes)
    return dataclasses.replace(case, simulation=sim), note


def stretch_end(case: dynamics.Case, length: float) -> float:
    """m, ``end_x`` of a run over the first ``length`` m of the case's pantograph path (as
    benchmarks/bench_throughput.py cuts it)."""
    from pantowind.catenary import build_model, load_design

    model = build_model(load_design(case.catenary), element_length=case.element_length)
    return dynamics.run_path(model, case.simulation, len(case.pantographs)).start_x + length


def run_path(case: dynamics.Case, bc: BudgetCase, seed: int | None) -> tuple[list, float, dict]:
    """Prepare and run ``case`` (the budget case's wind and seed): (statistics per pantograph,
    CPU s per simulated s, solver record). A run over the first 5 m comes first, so that the
    numba kernels of the path are compiled (or loaded) before the timed run."""
    prep = dynamics.prepare(case, mean_wind_speeds=[bc.mean_wind_speed]
                            if bc.mean_wind_speed > 0 else [])
    seed = seed if bc.turbulence_intensity > 0 else None
    start = dynamics.run_path(prep.model, case.simulation, len(case.pantographs)).start_x
    short = dataclasses.replace(case.simulation, end_x=start + 5.0)
    dynamics.run(dataclasses.replace(prep, case=dataclasses.replace(case, simulation=short)),
                 bc.mean_wind_speed, bc.turbulence_intensity, seed)
    res = dynamics.run(prep, bc.mean_wind_speed, bc.turbulence_intensity, seed)
    s = res.solver
    simulated = s["n_steps"] * case.simulation.time_step
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        stats = assessment.run_statistics(res)
    return stats, s["cpu_time_s"] / simulated, dict(s)


def allowance(kind: str, value: float, ref: float) -> float:
    return value * abs(ref) if kind == "rel" else value


def _fmt(key: str, v: float) -> str:
    if not math.isfinite(v):
        return "nan"
    if key.endswith("_m"):
        return f"{1e3 * v:.2f} mm"
    if key.endswith("_pct"):
        return f"{v:.3f} %"
    return f"{v:.3f} N"


def budget_table(ref: dict, today: dict, new: dict | None) -> tuple[list[str], bool]:
    """Lines of the table of one pantograph, and whether every cell of the new path passes."""
    head = (f"{'statistic':15s} {'reference':>11s} {'default':>11s} {'new':>11s} "
            f"{'|def-ref|':>11s} {'|new-ref|':>11s} {'allowance':>11s}  new")
    lines, ok = [head, "-" * len(head)], True
    for key, label, kind, value in STATISTICS:
        r, t = ref[key], today[key]
        d_t, allow = abs(t - r), allowance(kind, value, r)
        if new is None:
            n_txt = d_n_txt = verdict = "-"
        else:
            n = new[key]
            d_n = abs(n - r)
            passed = bool(d_n <= d_t + allow) or (math.isnan(r) and math.isnan(n))
            ok &= passed
            n_txt, d_n_txt, verdict = _fmt(key, n), _fmt(key, d_n), "pass" if passed else "FAIL"
        lines.append(f"{label:15s} {_fmt(key, r):>11s} {_fmt(key, t):>11s} {n_txt:>11s} "
                     f"{_fmt(key, d_t):>11s} {d_n_txt:>11s} {_fmt(key, allow):>11s}  {verdict}")
    return lines, ok


def run_case(bc: BudgetCase, seed: int | None, length: float, routes: list[dict]) -> bool:
    """Run the reference, the default path and each new route of one budget case and seed;
    print one table per route (or one without a new column when there is none)."""
    base = dynamics.load_case(bc.case_file)
    if bc.turbulence_intensity > 0 and base.wind is None:
        base = dataclasses.replace(base, wind=wind.WindSettings())
    end_x = stretch_end(base, length) if bc.stretch else None
    paths = {"reference": REFERENCE, "default": {}}
    paths |= {f"new {i + 1}": r for i, r in enumerate(routes)}
    out, notes, failed = {}, {}, {}
    for label, overrides in paths.items():
        case, notes[label] = with_settings(base, overrides, end_x)
        t0 = time.perf_counter()
        try:
            out[label] = run_path(case, bc, seed)
        except SimulationError as exc:
            if label in ("reference", "default"):
                raise
            failed[label] = str(exc)
            print(f"  {label}: the run failed: {exc}", flush=True)
            continue
        s = out[label][2]
        print(f"  {label}: dt {case.simulation.time_step:g} s, tol "
              f"{case.simulation.residual_tolerance:g} N, local_newton "
              f"{case.simulation.local_newton}: {s['n_steps']} steps, "
              f"{s['newton_iterations_mean']:.2f} it./step, {s['cpu_time_s']:.1f} CPU s, "
              f"{time.perf_counter() - t0:.0f} s wall (with preparation)", flush=True)
    wind_txt = (f"{bc.mean_wind_speed:g} m/s, {100 * bc.turbulence_intensity:g} %, seed {seed}"
                if bc.turbulence_intensity > 0 else "no wind")
    stretch = f", first {length:g} m" if bc.stretch else ", full line"
    ok = True
    for i, route in enumerate(routes or [None]):
        label = f"new {i + 1}"
        shown = "none" if route is None else (route_text(route) or "the default path")
        print(f"\n== {bc.name}: {wind_txt}{stretch}; new = {shown}")
        for k in ("reference", "default", label):
            if notes.get(k):
                print(f"  ({k}: {notes[k]})")
        if label in failed:
            print(f"  (new: the run failed: {failed[label]})")
        route_ok = route is None or label in out
        for p, ref in enumerate(out["reference"][0]):
            lines, passed = budget_table(ref, out["default"][0][p],
                                         out[label][0][p] if label in out else None)
            route_ok &= passed
            if len(out["reference"][0]) > 1:
                print(f"pantograph {p}")
            print("\n".join(lines))
        cpu = ", ".join(f"{k} {out[k][1]:.2f}" for k in ("reference", "default", label)
                        if k in out)
        print(f"CPU s per simulated s: {cpu}")
        if route is not None:
            print(f"budget: {'every cell passes' if route_ok else 'FAILS'}")
        ok &= route_ok
    return ok


def route_text(route: dict) -> str:
    return ",".join(f"{k}={v}" for k, v in route.items())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", action="append", choices=[*CASES, "all"],
                    help="budget case (repeatable; default wind30)")
    ap.add_argument("--length", type=float, default=600.0,
                    help="m of pantograph travel of the wind20/wind30 stretch (>= 600 for the "
                         "budget)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--new", action="append", default=[], metavar="ROUTE",
                    help="a new route: KEY=VALUE[,KEY=VALUE...] of SimulationSettings fields, "
                         "or 'default' (the default path again); repeatable, one table each")
    args = ap.parse_args()
    names = args.case or ["wind30"]
    if "all" in names:
        names = list(CASES)
    routes = [parse_overrides([] if r == "default" else r.split(",")) for r in args.new]
    if args.length < 600:
        print(f"note: --length {args.length:g} m is shorter than the budget's 600 m")
    ok = True
    for name in names:
        bc = CASES[name]()
        for seed in (args.seeds if bc.turbulence_intensity > 0 else [None]):
            ok &= run_case(bc, seed, args.length, routes)
    if routes:
        print(f"\nall cases: {'every cell passes' if ok else 'some cells FAIL'}")


if __name__ == "__main__":
    main()
