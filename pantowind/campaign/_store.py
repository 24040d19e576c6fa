"""The campaign store: one HDF5 file per finished job, a manifest, a rebuildable index, a lock.

Layout of a store directory (full reference: ``docs/hdf5-layout.md``, section "Campaign store")::

    DIR/campaign.json      manifest: fingerprint, package version, executor, axes, resolved config
    DIR/campaign.toml      verbatim copy of the campaign file
    DIR/index.csv          one row per stored job (a cache: rebuilt from jobs/ whenever stale)
    DIR/cells.csv          sequential campaigns: each cell's last decision (a cache, for status)
    DIR/run.lock           flock(2) lock held by the one `pantowind run` writing the store
    DIR/jobs/<job_id>.h5   one record per finished job (done or failed)
    DIR/jobs/corrupt/      damaged records found on a resume, moved aside (their jobs are rerun)

Only the parent process writes. A job record is written under a temporary name, checksummed
(SHA-256 over every dataset and attribute, stored as the root attribute ``checksum``), closed,
fsynced and renamed into place (rename is atomic on POSIX file systems), then the directory is
fsynced. A kill at any instant leaves either no record or a complete one; leftover temporary files
are removed by the next run.
"""

from __future__ import annotations

import contextlib
import csv
import datetime as _dt
import errno
import hashlib
import json
import os
import shutil
import signal
import socket
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pantowind.dynamics imports numba (a second): only when a run is read/written
    from ..dynamics.result import RunResult
from ..errors import ConfigError, Problem
from ._canonical import canonical
from ._jobs import Job, campaign_variants, expand_axes
from ._schema import DEFAULT_VARIANT, Campaign, StoppingSettings, WindAxes, load_campaign

STORE_FORMAT = "pantowind-campaign-store"
JOB_FORMAT = "pantowind-campaign-job"
STORE_LAYOUT_VERSION = 1

MANIFEST = "campaign.json"
CAMPAIGN_COPY = "campaign.toml"
INDEX = "index.csv"
LOCK = "run.lock"
JOBS = "jobs"
CORRUPT = "corrupt"

INDEX_COLUMNS = [
    "job_id",
    "wind_speed_mps",
    "turbulence_intensity",
    "realisation",
    "seed",
    "status",
    "error",
    "elapsed_s",
    "file_size",
    "file_mtime_ns",
]

#: Test hook: ``PANTOWIND_TEST_CRASH="stage:n"`` makes the writer SIGKILL itself the n-th time it
#: reaches ``stage`` (``job-write``: inside an open temporary record; ``job-rename``: record
#: complete and fsynced, not yet renamed; ``index-write``: inside the temporary index file;
#: ``manifest-write``: inside a temporary manifest file); ``"stage:n:ENOSPC"`` (any errno name)
#: raises that OSError there instead, as a full disk or an exceeded quota would.
CRASH_ENV = "PANTOWIND_TEST_CRASH"
_crash_counts: dict[str, int] = {}


def _crash_point(stage: str) -> None:
    spec = os.environ.get(CRASH_ENV)
    if not spec:
        return
    for item in spec.split(","):
        name, _, rest = item.partition(":")
        count, _, error = rest.partition(":")
        if name == stage:
            _crash_counts[stage] = _crash_counts.get(stage, 0) + 1
            if _crash_counts[stage] == int(count or 1):
                if error:
                    code = getattr(errno, error)
                    raise OSError(code, os.strerror(code))
                os.kill(os.getpid(), signal.SIGKILL)


def utc_now() -> str:
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


# ---------------------------------------------------------------------------- outcome of one job
@dataclass
class JobOutcome:
    """What a worker returns for one job (``status`` "done" or "failed")."""

    job: Job
    status: str
    result: RunResult | None = None
    statistics: list[dict[str, Any]] | None = None
    error: str = ""
    traceback: str = ""
    elapsed_s: float = 0.0  # wall time of the simulation itself [s]
    statistics_s: float = 0.0  # wall time of the per-job statistics [s]
    worker: str = ""
    cpu_s: float = 0.0  # CPU time of the worker process during the simulation [s]
    started_unix: float = 0.0  # time.time() in the worker when the job started [s]


# ---------------------------------------------------------------------------- checksums
def _value_bytes(v: Any) -> bytes:
    if isinstance(v, str):
        return b"s" + v.encode()
    if isinstance(v, bytes):
        return b"b" + v
    a = np.asarray(v)
    if a.dtype.kind == "O":
        return b"O" + b"\0".join(_value_bytes(x) for x in a.ravel().tolist())
    a = np.ascontiguousarray(a)
    return f"{a.dtype.str}{a.shape}".encode() + a.tobytes()


def record_digest(fh: Any) -> str:
    """SHA-256 over every attribute and dataset of an open HDF5 file (but the root ``checksum``)."""
    import h5py

    h = hashlib.sha256()
    names: list[str] = []
    fh.visit(names.append)
    for name, obj in [("/", fh)] + [(n, fh[n]) for n in sorted(names)]:
        for key in sorted(obj.attrs):
            if name == "/" and key == "checksum":
                continue
            h.update(f"\nA {name} {key} ".encode())
            h.update(_value_bytes(obj.attrs[key]))
        if isinstance(obj, h5py.Dataset):
            h.update(f"\nD {name} ".encode())
            h.update(_value_bytes(obj[()]))
        else:
            h.update(f"\nG {name}".encode())
    return h.hexdigest()


# ---------------------------------------------------------------------------- statistics in HDF5
def _write_statistics(group: Any, stats: list[dict[str, Any]]) -> None:
    import h5py

    keys: list[str] = []
    for s in stats:
        keys.extend(k for k in s if k not in keys)
    group.attrs["n_pantographs"] = len(stats)
    group.attrs["keys"] = np.array(keys, dtype=h5py.string_dtype())
    for k in keys:
        values = [s.get(k) for s in stats]
        if all(isinstance(v, str) for v in values):
            group.create_dataset(k, data=np.array(values, dtype=h5py.string_dtype()))
        elif all(isinstance(v, bool | np.bool_) for v in values):
            group.create_dataset(k, data=np.array(values, dtype=bool))
        elif all(isinstance(v, int | np.integer) and not isinstance(v, bool) for v in values):
            group.create_dataset(k, data=np.array(values, dtype=np.int64))
        else:
            data = np.array([np.nan if v is None else v for v in values], dtype=np.float64)
            group.create_dataset(k, data=data)


def _read_statistics(group: Any) -> list[dict[str, Any]]:
    n = int(group.attrs["n_pantographs"])
    keys = [k.decode() if isinstance(k, bytes) else str(k) for k in group.attrs["keys"]]
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for k in keys:
        data = group[k][()]
        for p in range(n):
            v = data[p]
            out[p][k] = v.decode() if isinstance(v, bytes) else v.item()
    return out


def read_record_statistics(path: Path) -> list[dict[str, Any]]:
    """The per-pantograph statistics of the done job record at ``path`` (KeyError if not done)."""
    import h5py

    with h5py.File(path, "r") as fh:
        if "statistics" not in fh:
            raise KeyError(f"job {path.stem} is {_attr(fh.attrs['status'])}, no statistics")
        return _read_statistics(fh["statistics"])


# ---------------------------------------------------------------------------- job records
def _fsync_path(path: Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_job_record(jobs_dir: Path, outcome: JobOutcome, fingerprint: str) -> Path:
    """Write one job's record atomically; returns its final path. On any error (a full disk,
    a removed directory) the temporary file is removed and the error raised: no record is ever
    half-written under its final name."""
    job = outcome.job
    final = jobs_dir / f"{job.job_id}.h5"
    tmp = jobs_dir / f".{job.job_id}.{os.getpid()}.tmp"
    try:
        _write_record(tmp, outcome, fingerprint)
        _fsync_path(tmp)
        _crash_point("job-rename")
        os.replace(tmp, final)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_path(jobs_dir, directory=True)
    return final


def _write_record(tmp: Path, outcome: JobOutcome, fingerprint: str) -> None:
    import h5py

    from ..dynamics.result import write_run

    job = outcome.job
    with h5py.File(tmp, "w") as fh:
        a = fh.attrs
        a["format"] = JOB_FORMAT
        a["layout_version"] = STORE_LAYOUT_VERSION
        a["job_id"] = job.job_id
        a["fingerprint"] = fingerprint
        a["status"] = outcome.status
        a["wind_speed_mps"] = float(job.wind_speed_mps)
        a["turbulence_intensity"] = float(job.turbulence_intensity)
        a["realisation"] = int(job.realisation)
        a["seed"] = np.int64(job.seed)
        a["variant"] = job.variant
        a["error"] = outcome.error
        a["traceback"] = outcome.traceback
        a["elapsed_s"] = float(outcome.elapsed_s)
        a["statistics_s"] = float(outcome.statistics_s)
        a["cpu_s"] = float(outcome.cpu_s)
        a["started_unix"] = float(outcome.started_unix)
        a["worker"] = outcome.worker
        a["finished_utc"] = utc_now()
        if outcome.result is not None:
            write_run(fh.create_group("run"), outcome.result)
        if outcome.status == "done":
            _write_statistics(fh.create_group("statistics"), outcome.statistics or [])
        _crash_point("job-write")
        fh.attrs["checksum"] = record_digest(fh)


_RECORD_ATTRS = (
    "job_id", "wind_speed_mps", "turbulence_intensity", "realisation", "seed", "status", "error",
    "elapsed_s",
)


def _attr(v: Any) -> Any:
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v


def read_record_attrs(path: Path) -> dict[str, Any]:
    """The root attributes of a job record (no verification)."""
    import h5py

    with h5py.File(path, "r") as fh:
        return {k: _attr(v) for k, v in fh.attrs.items()}


def verify_job_record(path: Path, fingerprint: str | None = None) -> tuple[bool, str]:
    """(True, "") if ``path`` is a complete, undamaged record of this campaign, else (False, why)
    """
    import h5py

    try:
        with h5py.File(path, "r") as fh:
            attrs = fh.attrs
            if _attr(attrs.get("format")) != JOB_FORMAT:
                return False, "not a pantowind job record"
            if _attr(attrs.get("job_id")) != path.stem:
                return False, "job id does not match the file name"
            if fingerprint is not None and _attr(attrs.get("fingerprint")) != fingerprint:
                return False, "record belongs to another campaign fingerprint"
            stored = _attr(attrs.get("checksum"))
            if stored is None:
                return False, "no checksum (incomplete record)"
            if record_digest(fh) != stored:
                return False, "checksum mismatch (damaged record)"
            status = _attr(attrs.get("status"))
            if status == "done" and ("run" not in fh or "statistics" not in fh):
                return False, "done record without run data"
            if status not in ("done", "failed"):
                return False, f"unknown status {status!r}"
    except Exception as exc:  # h5py raises OSError, KeyError, RuntimeError ... on damaged files
        return False, f"unreadable ({type(exc).__name__}: {exc})"
    return True, ""


def reusable_records(sources: Iterable[str | Path], job_ids: Iterable[str], fingerprint: str,
                     store_dir: Path) -> dict[str, Path]:
    """Done records of ``job_ids`` in the other stores ``sources``: ``{job_id: record path}``,
    each verified (checksum, and ``fingerprint``, the campaign's) before it is offered; the first
    source that holds a job wins. A job id hashes everything that makes the job (physics, U, I,
    realisation, seed, variant), so a record under the same id is that job's result. Raises
    :class:`ConfigError` (key ``--reuse``) for a source that is not a campaign store or is
    ``store_dir`` itself. Reads only."""
    wanted = set(job_ids)
    found: dict[str, Path] = {}
    for source in sources:
        src = Path(source)
        if not (src / MANIFEST).is_file():
            raise ConfigError("not a pantowind campaign store (no campaign.json)",
                              file=str(src), key="--reuse")
        if src.resolve() == store_dir.resolve():
            raise ConfigError("is the store being run; name another store",
                              file=str(src), key="--reuse")
        for path in sorted((src / JOBS).glob("*.h5")):
            if path.stem not in wanted or path.stem in found:
                continue
            ok, _ = verify_job_record(path, fingerprint)
            if ok and read_record_attrs(path).get("status") == "done":
                found[path.stem] = path
    return found


def _index_row(path: Path, attrs: dict[str, Any]) -> dict[str, Any]:
    st = path.stat()
    row = {k: attrs.get(k) for k in _RECORD_ATTRS}
    row["error"] = str(row.get("error") or "").splitlines()[0] if row.get("error") else ""
    row["file_size"] = st.st_size
    row["file_mtime_ns"] = st.st_mtime_ns
    return row


def write_csv_cache(path: Path, fieldnames: Sequence[str], rows: Iterable[dict[str, Any]],
                    crash_stage: str | None = None) -> None:
    """Write a CSV cache of the store (``index.csv``, ``cells.csv``) atomically: a temporary file
    beside ``path``, renamed over it (removed on any error). Floats are written with ``repr`` so
    that they read back bitwise. Not fsynced: a cache is rebuilt from the records."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with tmp.open("w", newline="", encoding="utf-8") as fh:
            w = csv.DictWriter(fh, fieldnames=fieldnames, lineterminator="\n")
            w.writeheader()
            if crash_stage is not None:
                _crash_point(crash_stage)
            for row in rows:
                w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_index(store_dir: Path, rows: Iterable[dict[str, Any]]) -> None:
    """Write ``index.csv`` atomically (temporary file + rename)."""
    write_csv_cache(store_dir / INDEX, INDEX_COLUMNS, sorted(rows, key=lambda r: r["job_id"]),
                    crash_stage="index-write")


_INDEX_TYPES = {
    "wind_speed_mps": float, "turbulence_intensity": float, "realisation": int, "seed": int,
    "elapsed_s": float, "file_size": int, "file_mtime_ns": int,
}


def read_index(store_dir: Path) -> dict[str, dict[str, Any]]:
    """The rows of ``index.csv`` by job id ({} if absent or unreadable)."""
    path = store_dir / INDEX
    out: dict[str, dict[str, Any]] = {}
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                out[row["job_id"]] = {
                    k: (_INDEX_TYPES[k](v) if k in _INDEX_TYPES else v) for k, v in row.items()
                }
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    return out


def scan_records(store_dir: Path) -> dict[str, dict[str, Any]]:
    """Index rows of every record in ``jobs/``: from ``index.csv`` where it is current, else read
    from the record itself (the index is a cache; the records are the truth)."""
    jobs_dir = store_dir / JOBS
    index = read_index(store_dir)
    rows: dict[str, dict[str, Any]] = {}
    if not jobs_dir.is_dir():
        return rows
    for path in jobs_dir.glob("*.h5"):
        job_id = path.stem
        try:
            st = path.stat()
        except FileNotFoundError:
            continue
        row = index.get(job_id)
        if row is not None and row["file_size"] == st.st_size and (
            row["file_mtime_ns"] == st.st_mtime_ns
        ):
            rows[job_id] = row
            continue
        try:
            rows[job_id] = _index_row(path, read_record_attrs(path))
        except Exception:  # unreadable: reported as missing; a resume verifies and reruns it
            continue
    return rows


# ---------------------------------------------------------------------------- manifest
def _axes_dict(axes: WindAxes) -> dict[str, Any]:
    return {
        "mean_speeds": list(axes.mean_speeds),
        "turbulence_intensities": list(axes.turbulence_intensities),
        "realisations": axes.realisations,
        "base_seed": axes.base_seed,
        "common_random_numbers": axes.common_random_numbers,
    }


def _axes_from(d: dict[str, Any]) -> WindAxes:
    return WindAxes(
        tuple(float(u) for u in d["mean_speeds"]),
        tuple(float(i) for i in d["turbulence_intensities"]),
        int(d["realisations"]),
        int(d["base_seed"]),
        bool(d["common_random_numbers"]),
    )


def read_manifest(store_dir: Path) -> dict[str, Any] | None:
    path = store_dir / MANIFEST
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(f"unreadable store manifest: {exc}", file=str(path)) from None
    if manifest.get("format") != STORE_FORMAT:
        raise ConfigError("not a pantowind campaign store manifest", file=str(path))
    return manifest


def _write_atomically(path: Path, fill: Callable[[Path], None]) -> None:
    """``fill(tmp)`` writes a temporary file beside ``path``; it is fsynced and renamed over
    ``path`` (removed on any error), then the directory is fsynced."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        fill(tmp)
        _fsync_path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_path(path.parent, directory=True)


def _atomic_write_text(path: Path, text: str) -> None:
    def fill(tmp: Path) -> None:
        with tmp.open("w", encoding="utf-8") as fh:
            fh.write(text)
            _crash_point("manifest-write")

    _write_atomically(path, fill)


def write_manifest(store_dir: Path, campaign: Campaign, previous: dict[str, Any] | None) -> None:
    now = utc_now()
    manifest = {
        "format": STORE_FORMAT,
        "layout_version": STORE_LAYOUT_VERSION,
        "name": campaign.name,
        "fingerprint": campaign.fingerprint,
        "package_version": campaign.package_version,
        "executor": campaign.executor_spec,
        "campaign_file": str(campaign.path.resolve()),
        "axes": _axes_dict(campaign.axes),
        "stopping": canonical(campaign.stopping),
        "variants": [list(v) for v in campaign_variants(campaign)],
        "resolved": canonical(campaign.fingerprint_content()),
        "created_utc": (previous or {}).get("created_utc", now),
        "updated_utc": now,
    }
    _atomic_write_text(store_dir / CAMPAIGN_COPY, campaign.text)
    _atomic_write_text(store_dir / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True) + "\n")


def _diff(old: Any, new: Any, path: str, out: list[str], limit: int = 12) -> None:
    if len(out) >= limit:
        return
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(set(old) | set(new)):
            sub = f"{path}.{k}" if path else k
            if k not in old:
                out.append(f"{sub}: new, = {json.dumps(new[k])[:80]}")
            elif k not in new:
                out.append(f"{sub}: removed (was {json.dumps(old[k])[:80]})")
            else:
                _diff(old[k], new[k], sub, out, limit)
    elif old != new:
        out.append(f"{path or '(root)'}: was {json.dumps(old)[:80]}, now {json.dumps(new)[:80]}")


def _assessment_only_hint(manifest: dict[str, Any], store_dir: Path, campaign: Campaign) -> str:
    """The next step when only the ``[assessment]`` table changed (thresholds, filter): the
    report applies another assessment to the stored runs without running anything."""
    diffs: list[str] = []  # all of them, not only the ones printed
    _diff(manifest.get("resolved"), canonical(campaign.fingerprint_content()), "", diffs,
          limit=1_000_000)
    if not diffs or not all(d.startswith("physics.assessment.") for d in diffs):
        return ""
    return (f". Only [assessment] changed, which needs no new run: `pantowind report {store_dir} "
            f"--assessment {campaign.path}` applies it to the stored runs")


def refuse_foreign_dir(store_dir: Path) -> None:
    """ConfigError if ``store_dir`` exists and is not a store (nor an empty or fresh one)."""
    if store_dir.exists() and not store_dir.is_dir():
        raise ConfigError("output exists and is not a directory", file=str(store_dir))
    if not store_dir.is_dir() or (store_dir / MANIFEST).exists():
        return
    foreign = [p.name for p in store_dir.iterdir() if p.name not in (LOCK, JOBS, INDEX)]
    if foreign or any((store_dir / JOBS).glob("*.h5")):
        raise ConfigError(
            "output directory exists and is not a pantowind campaign store "
            f"(contains {', '.join(sorted(foreign)[:5]) or 'job records'}); choose another"
            " --out",
            file=str(store_dir),
        )


def refusal(store_dir: Path, reasons: list[str]) -> ConfigError:
    """The error of a refused resume, one problem per reason of :func:`check_compatible`."""
    return ConfigError([
        Problem(str(store_dir), "", f"refusing to resume: {r}" + (
            "" if "--out" in r else ". Use another --out, or delete the directory to start over."))
        for r in reasons
    ])


def check_compatible(store_dir: Path, manifest: dict[str, Any], campaign: Campaign) -> list[str]:
    """Why ``campaign`` may not resume the store (empty list: it may; additive changes allowed)."""
    reasons: list[str] = []
    stored_name = manifest.get("name")
    if stored_name is not None and stored_name != campaign.name:
        return [f"this is the store of another campaign ({stored_name!r}, not "
                f"{campaign.name!r}): give campaign {campaign.name!r} another --out"]
    if manifest["fingerprint"] != campaign.fingerprint:
        diffs: list[str] = []
        _diff(manifest.get("resolved"), canonical(campaign.fingerprint_content()), "", diffs)
        reasons.append(
            "the campaign changed since this store was written (fingerprint "
            f"{manifest['fingerprint'][:12]} -> {campaign.fingerprint[:12]}): "
            + ("; ".join(diffs) if diffs else "resolved configuration differs")
            + _assessment_only_hint(manifest, store_dir, campaign)
        )
    old = _axes_from(manifest["axes"])
    new = campaign.axes
    gone_u = [u for u in old.mean_speeds if u not in new.mean_speeds]
    gone_i = [i for i in old.turbulence_intensities if i not in new.turbulence_intensities]
    if gone_u:
        reasons.append(f"wind.mean_speeds: {gone_u} removed (a resume may only add speeds)")
    if gone_i:
        reasons.append(
            f"wind.turbulence_intensities: {gone_i} removed (a resume may only add intensities)"
        )
    if new.realisations < old.realisations:
        reasons.append(
            f"wind.realisations: {old.realisations} -> {new.realisations} "
            "(a resume may only add realisations)"
        )
    return reasons


# ---------------------------------------------------------------------------- lock
class StoreLock:
    """An exclusive ``flock`` on ``DIR/run.lock``; released by the kernel if the process dies."""

    def __init__(self, store_dir: Path):
        self.path = store_dir / LOCK
        self.fd: int | None = None

    def acquire(self) -> None:
        import fcntl

        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise ConfigError(
                f"another `pantowind run` is writing this store ({holder}); wait for it to finish "
                "or choose another --out",
                file=str(self.path.parent),
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()} since {utc_now()}".encode(), 0)
        self.fd = fd

    def release(self) -> None:
        if self.fd is not None:
            import fcntl

            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


# ---------------------------------------------------------------------------- writer
class StoreWriter:
    """The parent process's handle on a store: lock, manifest, verified records, writes."""

    def __init__(self, store_dir: str | Path, campaign: Campaign,
                 critical: Callable[[], contextlib.AbstractContextManager] | None = None):
        self.dir = Path(store_dir)
        # every write runs inside critical() (the runner defers a first SIGINT/SIGTERM there)
        self.critical = critical or contextlib.nullcontext
        self.campaign = campaign
        self.jobs_dir = self.dir / JOBS
        self.lock = StoreLock(self.dir)
        self.rows: dict[str, dict[str, Any]] = {}
        self.moved_aside: list[tuple[str, str]] = []

    def precheck(self) -> None:
        """Before anything is written: refuse a directory that is not a store; for an existing
        store, take the lock and refuse an incompatible campaign (the lock is then released)."""
        refuse_foreign_dir(self.dir)
        if not self.dir.is_dir():
            return
        self.lock.acquire()
        try:
            self._check_manifest()
        except BaseException:
            self.lock.release()
            raise

    def _check_manifest(self) -> dict[str, Any] | None:
        manifest = read_manifest(self.dir)
        if manifest is not None:
            reasons = check_compatible(self.dir, manifest, self.campaign)
            if reasons:
                raise refusal(self.dir, reasons)
        return manifest

    def open(self) -> None:
        """Create or resume the store: lock, check the manifest against the campaign, write it,
        clean up temporary files, verify every record."""
        if self.lock.fd is None:
            self.precheck()
        self.dir.mkdir(parents=True, exist_ok=True)
        if self.lock.fd is None:
            self.lock.acquire()
        try:
            with self.critical():
                manifest = self._check_manifest()
                self.jobs_dir.mkdir(exist_ok=True)
                write_manifest(self.dir, self.campaign, manifest)
                for tmp in list(self.jobs_dir.glob(".*.tmp")) + list(self.dir.glob(".*.tmp")):
                    tmp.unlink(missing_ok=True)
                self._verify_all()
                write_index(self.dir, self.rows.values())
        except BaseException:
            self.lock.release()
            raise

    def _verify_all(self) -> None:
        index = read_index(self.dir)
        for path in sorted(self.jobs_dir.glob("*.h5")):
            ok, why = verify_job_record(path, self.campaign.fingerprint)
            if not ok:
                corrupt = self.jobs_dir / CORRUPT
                corrupt.mkdir(exist_ok=True)
                stamp = utc_now().replace(":", "").replace("-", "")
                shutil.move(str(path), corrupt / f"{path.stem}.{stamp}.h5")
                self.moved_aside.append((path.stem, why))
                continue
            row = index.get(path.stem)
            st = path.stat()
            if row is None or row["file_size"] != st.st_size or row["file_mtime_ns"] != (
                st.st_mtime_ns
            ):
                row = _index_row(path, read_record_attrs(path))
            self.rows[path.stem] = row

    def write(self, outcome: JobOutcome) -> None:
        """Write one job's record (atomically; OSError if the store cannot be written)."""
        with self.critical():
            path = write_job_record(self.jobs_dir, outcome, self.campaign.fingerprint)
        job = outcome.job
        attrs = {
            "job_id": job.job_id,
            "wind_speed_mps": float(job.wind_speed_mps),
            "turbulence_intensity": float(job.turbulence_intensity),
            "realisation": int(job.realisation),
            "seed": int(job.seed),
            "status": outcome.status,
            "error": outcome.error,
            "elapsed_s": float(outcome.elapsed_s),
        }
        self.rows[job.job_id] = _index_row(path, attrs)

    def adopt(self, record: Path) -> None:
        """Copy a verified record of another store (:func:`reusable_records`) into this one,
        atomically, like a record this run wrote (OSError if the store cannot be written)."""
        final = self.jobs_dir / record.name
        with self.critical():
            _write_atomically(final, lambda tmp: shutil.copyfile(record, tmp))
        self.rows[record.stem] = _index_row(final, read_record_attrs(final))

    def write_index(self) -> None:
        with self.critical():
            write_index(self.dir, self.rows.values())

    def close(self) -> None:
        """Write the index (best effort: it is a cache) and release the lock."""
        if self.lock.fd is None:
            return
        try:
            if (self.dir / MANIFEST).exists():
                with contextlib.suppress(OSError):
                    self.write_index()
        finally:
            self.lock.release()


# ---------------------------------------------------------------------------- read-only view
#: The columns of :meth:`Store.jobs` and :meth:`Store.status_table`.
JOB_ROW_KEYS = ("job_id", "wind_speed_mps", "turbulence_intensity", "variant", "realisation",
                "seed", "status", "error", "elapsed_s")
STATUS_ROW_KEYS = ("wind_speed_mps", "turbulence_intensity", "variant", "done", "failed",
                   "missing", "total")


class Store:
    """Read-only view of a campaign store (safe while a run is writing it).

    ``jobs()`` lists every job of the campaign with its status (``done``, ``failed`` or
    ``missing``); ``load_result`` / ``load_statistics`` read one job's record.
    """

    def __init__(self, store_dir: str | Path):
        self.path = Path(store_dir)
        manifest = read_manifest(self.path)
        if manifest is None:
            raise ConfigError(
                "not a pantowind campaign store (no campaign.json)", file=str(self.path)
            )
        self.manifest: dict[str, Any] = manifest
        self.fingerprint: str = manifest["fingerprint"]
        self.name: str = manifest["name"]
        self.package_version: str = manifest["package_version"]
        self.axes: WindAxes = _axes_from(manifest["axes"])
        #: ``(name, fingerprint)`` of every variant, the default first.
        self.variants: tuple[tuple[str, str], ...] = tuple(
            (str(n), str(f)) for n, f in manifest.get("variants", ())
        ) or ((DEFAULT_VARIANT, self.fingerprint),)
        self._campaign: Campaign | None = None

    @property
    def campaign(self) -> Campaign:
        """The campaign (reloaded from the store's copy of the campaign file)."""
        if self._campaign is None:
            self._campaign = load_campaign(
                self.manifest["campaign_file"],
                text=(self.path / CAMPAIGN_COPY).read_text(encoding="utf-8"),
                executor=self.manifest["executor"],
            )
        return self._campaign

    def expected_jobs(self) -> list[Job]:
        """Every job of the campaign as last run on this store."""
        return expand_axes(self.axes, self.fingerprint, self.variants)

    @property
    def variant_names(self) -> tuple[str, ...]:
        """The campaign's variants, ``default`` first."""
        return tuple(n for n, _ in self.variants)

    def jobs(self) -> Any:
        """pandas DataFrame, one row per job: ``job_id, wind_speed_mps, turbulence_intensity,
        variant, realisation, seed, status ("done"|"failed"|"missing"), error, elapsed_s``."""
        import pandas as pd

        return pd.DataFrame(self.job_rows(), columns=list(JOB_ROW_KEYS))

    def job_rows(self) -> list[dict[str, Any]]:
        """The rows of :meth:`jobs` as dicts (keys :data:`JOB_ROW_KEYS`), without pandas."""
        rows = scan_records(self.path)
        out = []
        for job in self.expected_jobs():
            row = rows.get(job.job_id)
            out.append(
                {
                    "job_id": job.job_id,
                    "wind_speed_mps": job.wind_speed_mps,
                    "turbulence_intensity": job.turbulence_intensity,
                    "variant": job.variant,
                    "realisation": job.realisation,
                    "seed": job.seed,
                    "status": row["status"] if row else "missing",
                    "error": (row.get("error") or "") if row else "",
                    "elapsed_s": row["elapsed_s"] if row else float("nan"),
                }
            )
        return out

    def status_table(self) -> Any:
        """pandas DataFrame per (U, I, variant): ``done, failed, missing, total`` (variants in
        the campaign's order)."""
        import pandas as pd

        return pd.DataFrame(self.status_rows(), columns=list(STATUS_ROW_KEYS))

    def status_rows(self) -> list[dict[str, Any]]:
        """The rows of :meth:`status_table` as dicts (keys :data:`STATUS_ROW_KEYS`), sorted by U,
        I and the campaign's order of variants, without pandas."""
        order = {name: k for k, name in enumerate(self.variant_names)}
        counts: dict[tuple[float, float, str], dict[str, int]] = {}
        for job in self.job_rows():
            key = (job["wind_speed_mps"], job["turbulence_intensity"], job["variant"])
            c = counts.setdefault(key, {"done": 0, "failed": 0, "missing": 0})
            c[job["status"]] += 1
        return [
            {"wind_speed_mps": u, "turbulence_intensity": i, "variant": v, **c,
             "total": sum(c.values())}
            for (u, i, v), c in sorted(counts.items(),
                                       key=lambda kv: (kv[0][0], kv[0][1], order[kv[0][2]]))
        ]

    def record_path(self, job_id: str) -> Path:
        path = self.path / JOBS / f"{job_id}.h5"
        if not path.exists():
            raise KeyError(f"job {job_id} has no record in {self.path}")
        return path

    def load_record(self, job_id: str) -> dict[str, Any]:
        """Root attributes of a job record (status, error, traceback, timings, ...)."""
        return read_record_attrs(self.record_path(job_id))

    def load_result(self, job_id: str) -> RunResult:
        """The recorded histories of a done job (KeyError if the job is not done)."""
        import h5py

        from ..dynamics.result import read_run

        with h5py.File(self.record_path(job_id), "r") as fh:
            if "run" not in fh:
                raise KeyError(f"job {job_id} is {_attr(fh.attrs['status'])}, it has no run data")
            return read_run(fh["run"])

    def load_statistics(self, job_id: str) -> list[dict[str, Any]]:
        """The per-pantograph statistics of a done job (KeyError if not done)."""
        return read_record_statistics(self.record_path(job_id))

    @property
    def stopping(self) -> StoppingSettings:
        """The ``[stopping]`` settings of the campaign as last run on this store."""
        d = self.manifest.get("stopping") or {}
        return StoppingSettings(str(d.get("rule", "none")), int(d.get("min_realisations", 10)))

    def cell_rows(self) -> list[dict[str, Any]]:
        """One dict per (U, I, variant) of a sequential campaign (campaign order), as its last run
        decided it (``cells.csv``, written with the index): ``done, failed, maximum``
        [realisations], ``prefix`` (realisations 0..prefix-1 done), ``n_used`` (realisations the
        verdict uses; records beyond it are kept, unused), ``stop_reason`` ("decided", "maximum
        reached", "failed realisation" or "running"). The counts are the records' own (current
        even while a run writes); a cell no run has decided on yet is "running" with n_used 0.
        Reads the index only (no record, no pandas)."""
        from ._sequential import RUNNING, cell_of, read_cells

        decided = read_cells(self.path)
        rows = scan_records(self.path)
        out: dict[tuple[float, float, str], dict[str, Any]] = {}
        for job in self.expected_jobs():
            key = cell_of(job)
            if key not in out:
                last = decided.get(key, {})
                out[key] = {"wind_speed_mps": key[0], "turbulence_intensity": key[1],
                            "variant": key[2], "done": 0, "failed": 0, "maximum": 0,
                            "prefix": int(last.get("prefix", 0)),
                            "n_used": int(last.get("n_used", 0)),
                            "stop_reason": last.get("stop_reason", RUNNING)}
            cell = out[key]
            cell["maximum"] += 1
            status = rows.get(job.job_id, {}).get("status")
            if status in ("done", "failed"):
                cell[status] += 1
        return list(out.values())

    def cells(self) -> Any:
        """:meth:`cell_rows` as a pandas DataFrame (columns ``_sequential.CELL_COLUMNS``)."""
        import pandas as pd

        from ._sequential import CELL_COLUMNS

        return pd.DataFrame(self.cell_rows(), columns=CELL_COLUMNS)

    def failed_jobs(self) -> list[dict[str, Any]]:
        """The failed jobs in campaign order: ``job_id, wind_speed_mps, turbulence_intensity,
        variant, realisation, error`` (the index only, no pandas)."""
        rows = scan_records(self.path)
        return [
            {"job_id": j.job_id, "wind_speed_mps": j.wind_speed_mps,
             "turbulence_intensity": j.turbulence_intensity, "variant": j.variant,
             "realisation": j.realisation, "error": rows[j.job_id].get("error") or ""}
            for j in self.expected_jobs()
            if rows.get(j.job_id, {}).get("status") == "failed"
        ]


def open_store(store_dir: str | Path) -> Store:
    """Read-only view of the campaign store in ``store_dir`` (ConfigError if it is not one)."""
    return Store(store_dir)
