"""The ``local`` engine (joblib's loky workers) against the multiprocessing pool of an earlier
revision, interleaved in one sitting.

    .venv/bin/python benchmarks/bench_local_engine.py [--rev REV] [--pairs 3] [--toy-jobs 120]
                                                      [--toy-pairs 3] [--no-smoke]

Runs ``run_campaign`` with ``backend="local"`` and ``-j 2`` into fresh temporary stores, once with
this tree's :class:`LocalEngine` and once with ``LocalPool`` of ``campaign/_pool.py`` at git
revision ``--rev`` (the whole package of that revision extracted with ``git archive``; only the pool
is taken from it, the runner, store and physics are this tree's), the order alternating from pair
to pair, after one untimed run (a cold numba cache compiles the kernels in the first run):

- the smoke campaign (``campaigns/smoke.toml``, 8 jobs of a few seconds each);
- a campaign of ``--toy-jobs`` jobs of the toy executor of the tests (``tests/campaign/toy.py``,
  a few ms each): what the engine costs per job (submission, result transfer).

Prints the wall time of every run (and the CPU time of the parent and of the worker processes),
the ratio this tree / baseline of each pair, their median and the ratio of the sums, and how many
times the worker context was loaded by this tree's workers (once per worker process, against the
number of jobs).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _git_baseline import package_from_git
from bench_campaign import machine

import pantowind.campaign._local as local
from pantowind.campaign import load_campaign, run_campaign

REPO = Path(__file__).resolve().parents[1]
#: The last revision whose local backend is the multiprocessing pool (campaign/_pool.py).
BASELINE = "dd21cd3"

TOY = """\
[campaign]
name = "toy-bench"
description = "many short jobs of the toy executor"
[model]
natural_frequency_hz = 1.3
damping_ratio = 0.08
[simulation]
duration = 2.0
time_step = 0.002
[record]
interval = 0.01
[wind]
mean_speeds = [20.0, 30.0]
turbulence_intensities = [0.1, 0.2]
realisations = {realisations}
base_seed = 4242
common_random_numbers = false
[assessment]
stat_max_N = 300.0
"""


class CountingEngine(local.LocalEngine):
    """This tree's engine, noting how many workers loaded the context before it stops."""

    last: CountingEngine | None = None

    def terminate(self) -> None:
        self.loads = self.context_loads()
        CountingEngine.last = self
        super().terminate()


@contextlib.contextmanager
def engine(cls):
    saved = local.LocalEngine
    local.LocalEngine = cls  # what the runner imports when it starts the local backend
    try:
        yield
    finally:
        local.LocalEngine = saved


def children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def one_run(path: Path, cls) -> tuple[float, float, float, int]:
    """Wall time, CPU time of this process and of its (ended) worker processes, jobs run."""
    with tempfile.TemporaryDirectory(prefix="bench-engine-") as tmp, engine(cls):
        t0, c0, k0 = time.perf_counter(), time.process_time(), children_cpu()
        s = run_campaign(load_campaign(path), Path(tmp) / "store", n_jobs=2, progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        time.sleep(0.5)  # the workers are reaped (their CPU time is then counted)
        workers_cpu = children_cpu() - k0
    assert s.done == s.total, (s.done, s.total, s.failures[:3])
    return wall, cpu, workers_cpu, s.ran


def compare(label: str, path: Path, old, pairs: int) -> None:
    print(f"\n{label}: {pairs} pairs, -j 2, the order alternating, after one run not timed "
          "(numba's cache, the page cache)", flush=True)
    one_run(path, CountingEngine)
    ratios, walls, cpus = [], {"loky": [], "pool": []}, {"loky": [], "pool": []}
    for i in range(pairs):
        order = [("pool", old), ("loky", CountingEngine)]
        if i % 2:
            order.reverse()
        got = {}
        for name, cls in order:
            got[name], cpu, workers_cpu, ran = one_run(path, cls)
            walls[name].append(got[name])
            cpus[name].append(cpu)
            extra = ""
            if name == "loky":
                extra = (f"; context loaded {CountingEngine.last.loads} times for {ran} jobs "
                         f"on 2 workers")
            print(f"  pair {i + 1} {name:4s} wall {got[name]:8.2f} s, CPU parent {cpu:6.2f} s, "
                  f"workers {workers_cpu:6.2f} s  (load average {os.getloadavg()[0]:.1f})"
                  f"{extra}", flush=True)
        ratios.append(got["loky"] / got["pool"])
        print(f"  pair {i + 1} loky / pool = {ratios[-1]:.3f}", flush=True)
    print(f"{label}: parent CPU, loky / pool ratio of the sums "
          f"{sum(cpus['loky']) / sum(cpus['pool']):.3f}", flush=True)
    print(f"{label}: loky / pool median of the pairs {statistics.median(ratios):.3f} "
          f"(range {min(ratios):.3f}-{max(ratios):.3f}), ratio of the sums "
          f"{sum(walls['loky']) / sum(walls['pool']):.3f}; medians loky "
          f"{statistics.median(walls['loky']):.2f} s, pool "
          f"{statistics.median(walls['pool']):.2f} s", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", default=BASELINE, help=f"baseline revision (default {BASELINE})")
    ap.add_argument("--pairs", type=int, default=3, help="smoke-campaign pairs (default 3)")
    ap.add_argument("--toy-jobs", type=int, default=120, help="toy jobs (multiple of 4)")
    ap.add_argument("--toy-pairs", type=int, default=3, help="toy-campaign pairs (default 3)")
    ap.add_argument("--no-smoke", action="store_true", help="only the toy campaign")
    args = ap.parse_args()

    old = importlib.import_module(package_from_git(args.rev) + ".campaign._pool").LocalPool
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}  machine: {machine()}, "
          f"load average {os.getloadavg()[0]:.1f} at start")
    print(f"baseline: LocalPool of {args.rev} (campaign/_pool.py); this tree: LocalEngine")
    with tempfile.TemporaryDirectory(prefix="bench-engine-toy-") as tmp:
        toy = Path(tmp) / "toy.toml"
        toy.write_text(TOY.format(realisations=args.toy_jobs // 4))
        saved = os.environ.get("PANTOWIND_CAMPAIGN_EXECUTOR")
        os.environ["PANTOWIND_CAMPAIGN_EXECUTOR"] = "tests.campaign.toy:ToyExecutor"
        os.environ["PYTHONPATH"] = os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])
        sys.path.insert(0, str(REPO))
        try:
            compare(f"toy campaign ({args.toy_jobs} jobs)", toy, old, args.toy_pairs)
        finally:
            if saved is None:
                os.environ.pop("PANTOWIND_CAMPAIGN_EXECUTOR")
            else:
                os.environ["PANTOWIND_CAMPAIGN_EXECUTOR"] = saved
    if not args.no_smoke:
        compare("smoke campaign (8 jobs)", REPO / "campaigns" / "smoke.toml", old, args.pairs)


if __name__ == "__main__":
    main()
