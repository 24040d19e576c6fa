"""Sequential campaigns (``[stopping] rule = "verdict"``): which job runs next, when a cell stops.

A cell is one (U, I, variant) of the campaign; its realisations 0..max-1 are its jobs. The
:class:`SequentialScheduler` hands out jobs lazily (:meth:`SequentialScheduler.__next__`, pulled by
a backend only when it has a free slot): always the lowest realisation not yet handed out among the
cells still open, cells in the campaign's order on a tie, so that work goes round-robin over the
open cells and every cell reaches its first look early. A cell's realisations from its next look
on wait for the decision at that look, so that no job beyond a stopping point is started and the
store holds the same records whatever the number of workers.

After each outcome (:meth:`SequentialScheduler.record`), once a cell's *done prefix*
(realisations 0..k-1 all done) passes a new look n of the rule's schedule, realisations 0..n-1
are decided on by the executor's ``decision`` (for the dynamics executor
``pantowind.assessment.cell_decision``), which looks at them only. A cell stops when the decision
is ``decided`` (``stop_reason`` "decided" or "maximum reached"), or when a failed realisation ends
its prefix before a decision ("failed realisation"); its remaining jobs are not handed out.
Records beyond a stopping point (from a fixed campaign's store, ``--reuse``, or a resume with
another ``min_realisations``) are kept, unused by the verdict.

Because a decision depends only on the statistics of the prefix, the stopping point of every cell,
and so every reported number, is the same whatever the number of workers, the backend, the order
in which outcomes arrive, or the kills and resumes in between.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError, RunStopped
from ._jobs import Job
from ._schema import Campaign

#: ``stop_reason`` of a cell whose prefix ends at a failed realisation before a decision.
FAILED_REALISATION = "failed realisation"
RUNNING = "running"
#: The per-cell table a sequential run writes beside ``index.csv`` (``pantowind status`` reads it).
CELLS = "cells.csv"
CELL_COLUMNS = [
    "wind_speed_mps", "turbulence_intensity", "variant", "done", "failed", "maximum", "prefix",
    "n_used", "stop_reason",
]

Cell = tuple[float, float, str]  # (U [m/s], I [-], variant)


def cell_of(job: Job) -> Cell:
    return (job.wind_speed_mps, job.turbulence_intensity, job.variant)


@dataclass
class Decider:
    """The campaign's stopping rule as the scheduler uses it: ``decide(variant, job_statistics)``
    returns the executor's decision (an object with ``decided``, ``n_used`` and ``stop_reason``:
    ``pantowind.assessment.CellDecision`` for the dynamics executor); ``looks`` are the
    realisation counts at which the rule looks."""

    decide: Callable[[str, list[list[dict[str, Any]]]], Any]
    looks: tuple[int, ...]
    maximum: int


def decider(campaign: Campaign) -> Decider:
    """The :class:`Decider` of a sequential ``campaign`` (ConfigError if its executor cannot
    decide verdicts)."""
    stop = campaign.stopping
    maximum = campaign.axes.realisations
    decide = getattr(campaign.executor, "decision", None)
    if decide is None:
        raise ConfigError(f"the job executor {campaign.executor_spec} has no verdict decision; "
                          "expected rule = \"none\"", file=str(campaign.path), key="stopping.rule")
    looks = _looks(campaign)

    def decide_cell(variant: str, job_statistics: list[list[dict[str, Any]]]) -> Any:
        return decide(campaign.variant(variant).physics, job_statistics,
                      min_realisations=stop.min_realisations, max_realisations=maximum)

    return Decider(decide_cell, looks, maximum)


@dataclass
class CellState:
    """One cell's jobs by realisation and what is known of them."""

    cell: Cell
    jobs: list[Job]
    status: list[str]  # per realisation: "done", "failed", "pending" or "issued"
    statistics: dict[int, list[dict[str, Any]]] = field(default_factory=dict)
    prefix: int = 0  # realisations 0..prefix-1 are done
    n_used: int = 0
    stop_reason: str = RUNNING
    next_free: int = 0  # lowest realisation that may still be pending
    decided_prefix: int = 0  # the look of the last decision

    @property
    def open(self) -> bool:
        return self.stop_reason == RUNNING

    def next_pending(self) -> int | None:
        while self.next_free < len(self.jobs) and self.status[self.next_free] != "pending":
            self.next_free += 1
        return self.next_free if self.next_free < len(self.jobs) else None


class SequentialScheduler:
    """Lazily pulled jobs of a sequential campaign, updated as outcomes arrive (module docstring).

    ``jobs``: every job of the campaign (the maximum plan); ``rows``: the store's index rows by job
    id (status); ``statistics(job_id)``: the stored statistics of a done job; ``retry_failed``:
    failed realisations are pending again.
    """

    def __init__(self, jobs: Iterable[Job], rows: dict[str, dict[str, Any]],
                 statistics: Callable[[str], list[dict[str, Any]]], rule: Decider,
                 retry_failed: bool = False):
        self.rule = rule
        self.cells: dict[Cell, CellState] = {}
        for job in sorted(jobs, key=lambda j: j.realisation):
            state = self.cells.get(cell_of(job))
            if state is None:
                state = self.cells[cell_of(job)] = CellState(cell_of(job), [], [])
            assert job.realisation == len(state.jobs), "realisations of a cell must be 0..max-1"
            stored = rows.get(job.job_id, {}).get("status", "pending")
            if stored == "failed" and retry_failed:
                stored = "pending"
            state.jobs.append(job)
            state.status.append(stored if stored in ("done", "failed") else "pending")
        self._statistics = statistics
        self.in_flight = 0
        for state in self.cells.values():
            self._update(state)

    # ------------------------------------------------------------------ handing out jobs
    def __iter__(self) -> Iterator[Job]:
        return self

    def has_next(self) -> bool:
        """Whether :meth:`__next__` has a job (without handing it out)."""
        return self._pick() is not None

    def __next__(self) -> Job:
        """The next job to start; StopIteration when none may start *now*. Unlike a plain
        iterator it may have jobs again once outcomes in flight are recorded (a look undecided):
        a backend asks again whenever a slot is free, and is done when nothing is in flight
        and nothing can be pulled."""
        state = self._pick()
        if state is None:
            raise StopIteration
        r = state.next_pending()
        state.status[r] = "issued"
        self.in_flight += 1
        return state.jobs[r]

    def _pick(self) -> CellState | None:
        best: CellState | None = None
        best_r = 0
        for state in self.cells.values():
            if not state.open:
                continue
            r = state.next_pending()
            if r is not None and r < self._horizon(state) and (best is None or r < best_r):
                best, best_r = state, r
        return best

    def _horizon(self, state: CellState) -> int:
        """Realisations below the cell's next look may run; the ones from it on wait for the
        decision there."""
        return next((n for n in self.rule.looks if n > state.prefix), self.rule.maximum)

    # ------------------------------------------------------------------ outcomes
    def record(self, job: Job, status: str) -> None:
        """The outcome of ``job`` (``"done"`` or ``"failed"``) is stored: update its cell."""
        state = self.cells[cell_of(job)]
        if state.status[job.realisation] == "issued":
            self.in_flight -= 1
        state.status[job.realisation] = status
        self._update(state)

    def _update(self, state: CellState) -> None:
        k = state.prefix
        while k < len(state.jobs) and state.status[k] == "done":
            k += 1
        state.prefix = k
        if not state.open:
            return
        look = max((n for n in self.rule.looks if n <= k), default=0)
        if look > state.decided_prefix:  # the prefix passed a new look: decide on 0..look-1
            state.decided_prefix = look
            decision = self._decide(state, look)
            if decision.decided:
                state.n_used, state.stop_reason = int(decision.n_used), str(decision.stop_reason)
                return
        state.n_used = k
        if _blocked(state, k):
            state.stop_reason = FAILED_REALISATION

    def _decide(self, state: CellState, n: int) -> Any:
        stats = []
        for r in range(n):
            if r not in state.statistics:
                state.statistics[r] = self._statistics(state.jobs[r].job_id)
            stats.append(state.statistics[r])
        try:
            return self.rule.decide(state.cell[2], stats)
        except Exception as exc:  # a rule that cannot decide: stop, keep every record
            u, i, v = state.cell
            raise RunStopped(f"the stopping rule failed on realisations 0..{n - 1} of U = {u:g} "
                             f"m/s, I = {i:g}, variant {v} ({type(exc).__name__}: {exc}); every "
                             "record is kept") from exc

    # ------------------------------------------------------------------ what is left
    def estimate_remaining(self) -> int:
        """Current estimate of the jobs still needed: jobs in flight, plus, for every open cell,
        the jobs up to its next look that are neither done nor handed out."""
        left = self.in_flight
        for state in self.cells.values():
            if state.open:
                left += state.status[:self._horizon(state)].count("pending")
        return left

    @property
    def finished(self) -> bool:
        """No cell is open any more."""
        return all(not s.open for s in self.cells.values())

    def cell_rows(self) -> list[dict[str, Any]]:
        """One row per cell (:data:`CELL_COLUMNS`), in the campaign's order."""
        return [
            {
                "wind_speed_mps": s.cell[0], "turbulence_intensity": s.cell[1],
                "variant": s.cell[2], "done": s.status.count("done"),
                "failed": s.status.count("failed"), "maximum": len(s.jobs), "prefix": s.prefix,
                "n_used": s.n_used, "stop_reason": s.stop_reason,
            }
            for s in self.cells.values()
        ]


def _blocked(state: CellState, k: int) -> bool:
    return k < len(state.jobs) and state.status[k] == "failed"


def write_cells(store_dir: Path, rows: list[dict[str, Any]]) -> None:
    """Write ``cells.csv`` atomically (a cache of the last decisions, for ``pantowind status``)."""
    from ._store import write_csv_cache

    write_csv_cache(store_dir / CELLS, CELL_COLUMNS, rows)


def read_cells(store_dir: Path) -> dict[Cell, dict[str, Any]]:
    """The rows of ``cells.csv`` by cell ({} if absent or unreadable)."""
    out: dict[Cell, dict[str, Any]] = {}
    ints = ("done", "failed", "maximum", "prefix", "n_used")
    try:
        with (store_dir / CELLS).open(newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                r = {k: (int(v) if k in ints else v) for k, v in row.items()}
                out[(float(row["wind_speed_mps"]), float(row["turbulence_intensity"]),
                     row["variant"])] = r
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    return out


@dataclass(frozen=True)
class PlanRange:
    """The jobs a sequential campaign still has to run, at least and at most.

    ``minimum``: the jobs of the open cells up to their next look (all of them if every cell
    decides there); ``maximum``: every job of the open cells up to ``[wind] realisations``;
    ``open_cells`` / ``cells``: the cells not stopped yet / all of them (a cell has stopped when
    the store's last run decided it, see ``cells.csv``)."""

    minimum: tuple[str, ...]
    maximum: tuple[str, ...]
    open_cells: int
    cells: int


def plan_range(campaign: Campaign, jobs: Iterable[Job], status: dict[str, str],
               store_dir: Path | None = None) -> PlanRange:
    """:class:`PlanRange` of ``jobs`` whose stored status is ``status[job_id]`` ("done",
    "failed", "reuse" or "pending"), from the decisions of ``store_dir``'s last run, if any.
    Reads only; needs no decision (so a dry run needs neither the statistics nor the rule)."""
    stopped = {c for c, row in (read_cells(store_dir) if store_dir is not None else {}).items()
               if row["stop_reason"] != RUNNING}
    by_cell: dict[Cell, list[Job]] = {}
    for job in jobs:
        by_cell.setdefault(cell_of(job), []).append(job)
    looks = _looks(campaign)
    minimum: list[str] = []
    maximum: list[str] = []
    for cell, cell_jobs in by_cell.items():
        if cell in stopped:
            continue
        cell_jobs.sort(key=lambda j: j.realisation)
        done = 0
        while done < len(cell_jobs) and status.get(cell_jobs[done].job_id) in ("done", "reuse"):
            done += 1
        target = next((n for n in looks if n > done), len(cell_jobs))
        todo = [j for j in cell_jobs if status.get(j.job_id) not in ("done", "reuse")]
        maximum += [j.job_id for j in todo]
        minimum += [j.job_id for j in todo if j.realisation < target]
    return PlanRange(tuple(minimum), tuple(maximum), len(by_cell) - len(stopped), len(by_cell))


def _looks(campaign: Campaign) -> tuple[int, ...]:
    stop = campaign.stopping
    schedule = getattr(campaign.executor, "look_schedule", None)
    if schedule is None:
        return tuple(range(stop.min_realisations, campaign.axes.realisations + 1))
    return tuple(schedule(stop.min_realisations, campaign.axes.realisations))
