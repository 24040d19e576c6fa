"""The sequential paper study against a fixed campaign: verdict table, jobs and run time.

Reads the summary CSVs that ``pantowind report DIR --summary-csv FILE`` writes, one of the
sequential store and any number of fixed ones (e.g. the quick campaign, 10 realisations per
cell, under its own binomial rule and under the sequential file's ``[assessment]``), and the
sequential store's jobs for their run time. Prints one markdown table with a row per (U, I):
realisations used, stop reason and, per criterion, the sequential verdict with its method and
the verdict of each fixed summary; then the totals.

    .venv/bin/python benchmarks/study_sequential_paper.py --store runs/cc-seq \\
        --sequential-summary seq.csv --fixed "n = 10, binomial=quick.csv" \\
        --fixed "n = 10, parametric=quick-parametric.csv"
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from pantowind.assessment import CRITERION_STATISTICS as CRITERIA
from pantowind.campaign import open_store

CELL = ["wind_speed_mps", "turbulence_intensity", "variant"]
KEY = CELL + ["pantograph"]
CODE = {"acceptable": "A", "not acceptable": "N", "undecided": "U"}


def verdict_rows(path: Path) -> pd.DataFrame:
    """The criterion rows of a summary CSV, one per (U, I, variant, pantograph, statistic)."""
    df = pd.read_csv(path)
    return df[df["statistic"].isin(CRITERIA) & df["verdict"].notna()]


def cell_key(u: float, i: float, variant: str, pantograph: int) -> tuple:
    """A (U, I, variant, pantograph) key that compares equal across CSVs."""
    return round(float(u), 6), round(float(i), 6), str(variant), int(pantograph)


def verdict_map(df: pd.DataFrame) -> dict[tuple, str]:
    """(U, I, variant, pantograph, statistic) -> verdict code."""
    return {cell_key(r.wind_speed_mps, r.turbulence_intensity, r.variant, r.pantograph)
            + (r.statistic,): CODE.get(r.verdict, str(r.verdict))
            for r in df.itertuples(index=False)}


def sequential_text(r: pd.Series) -> str:
    """The sequential verdict with its method: p parametric, b binomial, f binomial fallback."""
    fallback = isinstance(r.get("verdict_fallback"), str) and bool(r["verdict_fallback"])
    method = "f" if fallback else ("p" if r["verdict_method"] == "parametric" else "b")
    return f"{CODE.get(r['verdict'], r['verdict'])} ({method})"


def cell_table(seq: pd.DataFrame, fixed: dict[str, pd.DataFrame]) -> list[str]:
    """One row per (U, I, variant, pantograph); per criterion the sequential verdict, then the
    verdict of each fixed summary in the order given."""
    maps = [verdict_map(df) for df in fixed.values()]
    head = ["U (m/s)", "I", "n used", "stop"] + list(CRITERIA)
    lines = [f"criterion cells: sequential verdict (p parametric, b binomial, f binomial "
             f"fallback) / {' / '.join(fixed)}; A acceptable, N not acceptable, U undecided", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for key, cell in seq.groupby(KEY, sort=True):
        by = cell.set_index("statistic")
        first = by.iloc[0]
        k = cell_key(*key)
        cols = [f"{key[0]:g}", f"{key[1]:.0%}", f"{int(first['n_used'])}",
                str(first["stop_reason"])]
        for c in CRITERIA:
            text = sequential_text(by.loc[c]) if c in by.index else "-"
            cols.append(" / ".join([text] + [m.get(k + (c,), "-") for m in maps]))
        lines.append("| " + " | ".join(cols) + " |")
    return lines


def totals(store_dir: Path) -> list[str]:
    """Cells stopped, jobs the verdicts use (realisations below each cell's ``n_used``) and
    their summed job time."""
    store = open_store(store_dir)
    cells = store.cells()
    jobs = store.jobs().merge(cells[CELL + ["n_used"]], on=CELL)
    done = jobs[jobs["status"] == "done"]
    used = done[done["realisation"] < done["n_used"]]
    used_s = float(used["elapsed_s"].sum())
    stopped = int((cells["stop_reason"] != "running").sum())
    return [
        f"cells: {len(cells)}, stopped {stopped} "
        f"({', '.join(f'{k} {v}' for k, v in cells['stop_reason'].value_counts().items())})",
        f"jobs used by the verdicts: {len(used)} of {len(done)} done in the store",
        f"job time of the used jobs: {used_s / 3600:.2f} h (sum of elapsed_s); on 2 workers "
        f"about {used_s / 2 / 3600:.2f} h wall",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", type=Path, required=True, help="the sequential campaign's store")
    ap.add_argument("--sequential-summary", type=Path, required=True,
                    help="its summary CSV (pantowind report --summary-csv)")
    ap.add_argument("--fixed", action="append", default=[], metavar="NAME=FILE",
                    help="a fixed campaign's summary CSV, with the name shown in the table")
    args = ap.parse_args()
    fixed = {}
    for item in args.fixed:
        name, _, path = item.rpartition("=")
        fixed[name] = verdict_rows(Path(path))
    seq = verdict_rows(args.sequential_summary)
    print("\n".join(cell_table(seq, fixed)))
    print()
    print("\n".join(totals(args.store)))


if __name__ == "__main__":
    main()
