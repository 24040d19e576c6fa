"""Wall time of the commands that simulate nothing (``--help``, ``run --dry-run``, ``status``,
``report``) on a campaign store, for this tree and a baseline revision, interleaved.

Usage: ``.venv/bin/python benchmarks/bench_cli_latency.py [--store runs/smoke]
[--campaign campaigns/smoke.toml] [--baseline REV] [--repeat 5]``. The store is one written by
``make smoke`` (or ``pantowind run campaigns/smoke.toml --out runs/smoke``); the baseline a git
revision or a checkout (``git worktree add /tmp/base REV``). Each command runs in
a fresh process (``python -m pantowind.cli``), baseline and this tree one after the other, after
one warm-up run each (byte-compilation); printed: min and median wall [s], min CPU time (user +
system) [s], and the ratios of the minima (baseline / this tree).
"""

from __future__ import annotations

import argparse
import io
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Runs the CLI of the tree at sys.argv[1] (the editable install's finder set aside).
SHIM = (
    "import sys\n"
    "tree = sys.argv.pop(1)\n"
    "if tree:\n"
    "    sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f)]\n"
    "    sys.path.insert(0, tree)\n"
    "from pantowind.cli import main\n"
    "main(sys.argv[1:], prog_name='pantowind')\n"
)


def extract(rev: str) -> str:
    """The ``pantowind`` package of ``rev`` in a temporary directory; returns the directory."""
    folder = Path(tempfile.mkdtemp(prefix="pantowind-cli-baseline-"))
    tar = subprocess.run(["git", "archive", rev, "pantowind"], cwd=ROOT, check=True,
                         capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(tar)) as tf:
        tf.extractall(folder, filter="data")
    return str(folder)


def wall(tree: str, args: list[str]) -> tuple[float, float]:
    """(wall, CPU user + system) [s] of one run of the CLI with ``args``."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", SHIM, tree, *args], cwd=ROOT,
                          capture_output=True, text=True)
    dt = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args)} exited {proc.returncode}: {proc.stderr[-400:]}")
    return dt, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", default="runs/smoke")
    ap.add_argument("--campaign", default="campaigns/smoke.toml")
    ap.add_argument("--baseline", default=None,
                    help="git revision to compare with, or a checkout of it (a git worktree: "
                         "its numba cache persists between runs, an extracted revision's may not)")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    out = Path(tempfile.mkdtemp(prefix="pantowind-cli-report-"))
    commands = {
        "--help": ["--help"],
        "run --dry-run": ["run", args.campaign, "--dry-run", "--out", args.store],
        "status": ["status", args.store],
        "report (csv)": ["report", args.store, "--csv", str(out / "jobs.csv"),
                         "--summary-csv", str(out / "summary.csv")],
    }
    trees = {"this tree": ""}
    if args.baseline:
        tree = args.baseline if Path(args.baseline).is_dir() else extract(args.baseline)
        trees = {f"baseline {Path(args.baseline).name}": tree, **trees}
    times: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for label, cmd in commands.items():
        for tree in trees.values():
            wall(tree, cmd)  # warm-up: byte-compilation, file cache
        for _ in range(args.repeat):
            for name, tree in trees.items():
                times.setdefault((label, name), []).append(wall(tree, cmd))
    print(f"{'command':16} {'tree':28} {'wall min':>9} {'median':>7} {'CPU min':>8} [s]")
    for label in commands:
        for name in trees:
            w, c = zip(*times[(label, name)], strict=True)
            print(f"{label:16} {name:28} {min(w):9.2f} {statistics.median(w):7.2f} "
                  f"{min(c):8.2f}")
        if args.baseline:
            (wb, cb), (wn, cn) = ((min(t[0] for t in times[(label, n)]),
                                   min(t[1] for t in times[(label, n)])) for n in trees)
            print(f"{label:16} {'ratio baseline / this tree':28} {wb / wn:9.2f} {'':7} "
                  f"{cb / cn:8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
