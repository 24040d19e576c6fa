"""Campaign files: reading and validating them in full, before anything runs.

A campaign file is TOML with these tables (full reference: ``docs/campaigns.md``):

- ``[campaign]`` ``name`` (default: the file's stem), ``description``;
- ``[model]``, ``[simulation]``, ``[record]``: the same tables as a ``pantowind simulate`` case;
- ``[wind]``: the axes ``mean_speeds`` [m/s], ``turbulence_intensities`` [fractions],
  ``realisations``, ``base_seed``, ``common_random_numbers``, plus the spectral settings;
- ``[assessment]``: thresholds and filter settings for the statistics and the report;
- ``[stopping]``: ``rule`` (``"none"``: every realisation of ``[wind]``; ``"verdict"``: a cell
  stops once its verdict is decided, ``[wind] realisations`` being the maximum) and
  ``min_realisations`` (:class:`StoppingSettings`). Not part of the fingerprint;
- ``[variants.NAME.TABLE]``: model variants. Each overrides keys of the file's tables (any of
  :data:`VARIANT_TABLES`) and adds the variant NAME to the campaign's axes; the file's own tables
  are the variant ``default``. A variant is validated in full, its problems named
  ``variants.NAME.key``.

Every problem of the file is reported at once (:class:`pantowind.errors.ConfigError`).
"""

from __future__ import annotations

import copy
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from ..config import TableReader, load_toml
from ..errors import ConfigError, Problem
from ..wind import intensity_problem, mean_speed_problem, seed_problem
from ._canonical import canonical, content_hash
from ._executor import JobExecutor, executor_spec_from_env, load_executor

#: Seeds are keyed by wind speed at this resolution [m/s] and by intensity at this one [-].
SPEED_KEY_RESOLUTION = 1e-3
INTENSITY_KEY_RESOLUTION = 1e-6

#: The variant made of the file's own tables.
DEFAULT_VARIANT = "default"
#: Tables a variant may override.
VARIANT_TABLES = ("model", "simulation", "record", "aerodynamics", "wind", "assessment")
_VARIANT_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")

AXIS_KEYS = (
    "mean_speeds",
    "turbulence_intensities",
    "realisations",
    "base_seed",
    "common_random_numbers",
)


@dataclass(frozen=True)
class WindAxes:
    """The axes a campaign expands over.

    ``mean_speeds`` [m/s] and ``turbulence_intensities`` [-, fractions: 0.15 for 15 %] in the order
    given; ``realisations`` per (U, I); ``base_seed`` the entropy of every job's seed;
    ``common_random_numbers``: the same realisation index gets the same random stream at every
    (U, I), so that differences between speeds/intensities are not blurred by sampling noise.
    """

    mean_speeds: tuple[float, ...]
    turbulence_intensities: tuple[float, ...]
    realisations: int
    base_seed: int
    common_random_numbers: bool = False


#: ``[stopping] rule`` values: ``"none"`` (fixed campaign), ``"verdict"`` (sequential).
STOPPING_RULES = ("none", "verdict")


@dataclass(frozen=True)
class StoppingSettings:
    """When a cell (U, I, variant) stops: the ``[stopping]`` table of a campaign file.

    ``rule``: ``"none"`` runs every realisation of ``[wind] realisations`` (a fixed campaign);
    ``"verdict"`` makes the campaign sequential: a cell's realisations run in order and the cell
    stops at the first look at which every criterion of every pantograph is decided
    (``pantowind.assessment.cell_decision``), or at ``[wind] realisations``, then its maximum.
    ``min_realisations``: the first look of a sequential cell [realisations], at most
    ``[wind] realisations``; ignored by ``rule = "none"``.

    The table changes which jobs run, never what a job is: job ids, seeds and the fingerprint do
    not depend on it, so a sequential store is a subset of the fixed campaign's store.
    """

    rule: str = "none"
    min_realisations: int = 10

    @property
    def sequential(self) -> bool:
        """True for ``rule = "verdict"``."""
        return self.rule == "verdict"


@dataclass(frozen=True)
class Variant:
    """One model variant of a campaign: its name, physics (the executor's configuration), the
    resolved form of that physics and its fingerprint (the campaign's fingerprint content with
    this variant's physics; the ``default`` variant's is the campaign's fingerprint)."""

    name: str
    physics: Any
    resolved: Any
    fingerprint: str


@dataclass
class Campaign:
    """A validated campaign file.

    ``physics`` is the executor's configuration (for the dynamics executor: the simulate case, the
    wind settings and the assessment settings). ``resolved`` is its resolved, JSON-able form and
    ``fingerprint`` the hash of everything that gives a job its meaning: the resolved physics, the
    base seed, the common-random-numbers switch, the executor and the package version. The axes
    that may grow on a resume (speeds, intensities, realisations) are not in the fingerprint.
    """

    name: str
    path: Path
    text: str
    axes: WindAxes
    physics: Any
    resolved: Any
    executor_spec: str
    executor: JobExecutor = field(repr=False)
    package_version: str = __version__
    fingerprint: str = ""
    variants: tuple[Variant, ...] = ()
    stopping: StoppingSettings = field(default_factory=StoppingSettings)

    @property
    def variant_names(self) -> tuple[str, ...]:
        """``("default", ...)`` in the file's order."""
        return tuple(v.name for v in self.variants) or (DEFAULT_VARIANT,)

    def variant(self, name: str) -> Variant:
        """The variant called ``name`` (KeyError if there is none)."""
        for v in self.variants:
            if v.name == name:
                return v
        if name == DEFAULT_VARIANT:
            return Variant(name, self.physics, self.resolved, self.fingerprint)
        raise KeyError(f"campaign {self.name!r} has no variant {name!r}")

    @property
    def assessment(self) -> Any:
        """The assessment settings (an ``AssessmentSettings``; None if the executor has none)."""
        return getattr(self.physics, "assessment_settings", None)

    def fingerprint_content(self, resolved: Any = None) -> dict[str, Any]:
        """What the fingerprint hashes (stored in the store's ``campaign.json`` as ``resolved``);
        with ``resolved``, the same content for that (a variant's) resolved physics."""
        return {
            "package_version": self.package_version,
            "executor": self.executor_spec,
            "base_seed": self.axes.base_seed,
            "common_random_numbers": self.axes.common_random_numbers,
            "physics": canonical(self.resolved if resolved is None else resolved),
        }


def load_campaign(
    path: str | Path,
    *,
    text: str | None = None,
    executor: str | None = None,
) -> Campaign:
    """Read and validate a campaign file; raises :class:`ConfigError` listing every problem.

    ``text`` parses that TOML text as if it were the file at ``path`` (relative paths inside it
    resolve against ``path``'s directory; used to reload a store's copy). ``executor`` is a
    ``module:attribute`` spec (default: the dynamics executor; tests override it through the
    ``PANTOWIND_CAMPAIGN_EXECUTOR`` environment variable).
    """
    path = Path(path)
    if text is None:
        data = load_toml(path)
        text = path.read_text(encoding="utf-8")
    else:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"not valid TOML: {exc}", file=str(path)) from None
    spec = executor or executor_spec_from_env()
    try:
        job_executor = load_executor(spec)
    except (ImportError, AttributeError, ValueError) as exc:
        raise ConfigError(f"cannot load the job executor {spec!r}: {exc}", file=str(path)) from None

    root = TableReader(data, file=path, path="")
    meta = root.table("campaign", required=False)
    name = meta.string("name", default=path.stem)
    if not name.strip():
        meta.error("name", "expected a non-empty name")

    wind = root.table("wind")
    axes = _read_axes(wind)
    stopping = _read_stopping(root, axes)
    physics = job_executor.read_tables(root, wind)
    variant_tables = _variant_tables(root)
    problems: list[Problem] = []
    try:
        root.finish()
    except ConfigError as exc:
        problems = list(exc.problems)
    variant_physics = {
        vname: _read_variant(data, vname, overrides, path, job_executor, problems)
        for vname, overrides in variant_tables.items()
    }
    if problems:
        # Two readers may check a shared key (common_random_numbers: campaign and wind): one
        # message per problem.
        raise ConfigError(list(dict.fromkeys(problems)))

    campaign = Campaign(
        name=name,
        path=path,
        text=text,
        axes=axes,
        physics=physics,
        resolved=job_executor.describe(physics),
        executor_spec=spec,
        executor=job_executor,
        stopping=stopping,
    )
    campaign.fingerprint = content_hash(campaign.fingerprint_content())
    variants = [Variant(DEFAULT_VARIANT, physics, campaign.resolved, campaign.fingerprint)]
    for vname, vphysics in variant_physics.items():
        resolved = job_executor.describe(vphysics)
        variants.append(Variant(vname, vphysics, resolved,
                                content_hash(campaign.fingerprint_content(resolved))))
    campaign.variants = tuple(variants)
    return campaign


def _variant_tables(root: TableReader) -> dict[str, dict[str, Any]]:
    """The ``[variants.NAME]`` tables, checked for names and table names (problems recorded)."""
    root.ignore("variants")
    raw = root.data.get("variants", {})
    if not isinstance(raw, dict):
        root.error("variants", f"expected tables [variants.NAME.TABLE], got {raw!r}")
        return {}
    out: dict[str, dict[str, Any]] = {}
    for vname, tables in raw.items():
        key = f"variants.{vname}"
        if vname == DEFAULT_VARIANT or not _VARIANT_NAME.match(vname):
            root.problems.append(Problem(root.file, key, "expected a variant name of letters, "
                                         "digits, '_', '-', '.' other than 'default'"))
            continue
        if not isinstance(tables, dict) or not tables:
            root.problems.append(Problem(root.file, key, "expected one or more tables "
                                         f"[variants.{vname}.TABLE] (TABLE one of "
                                         f"{', '.join(VARIANT_TABLES)})"))
            continue
        ok = True
        for table, content in tables.items():
            if table not in VARIANT_TABLES or not isinstance(content, dict):
                root.problems.append(Problem(root.file, f"{key}.{table}", "unknown key: expected "
                                             f"a table, one of {', '.join(VARIANT_TABLES)}"))
                ok = False
        wind = tables.get("wind", {})
        for axis in AXIS_KEYS if isinstance(wind, dict) else ():
            if axis in wind:
                root.problems.append(Problem(root.file, f"{key}.wind.{axis}", "the axes "
                                             "belong to the file's [wind] table, not to a variant"))
                ok = False
        if ok:
            out[vname] = tables
    return out


def _merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``base`` with the keys of ``overrides`` replaced (tables merged key by key)."""
    out = copy.deepcopy(base)
    for k, v in overrides.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _read_variant(
    data: dict[str, Any],
    vname: str,
    overrides: dict[str, Any],
    path: Path,
    job_executor: JobExecutor,
    problems: list[Problem],
) -> Any:
    """The physics of variant ``vname``: the file's tables with the variant's overrides, read by
    the same readers. A problem the file's own tables do not have is the variant's: it is added
    to ``problems`` under ``variants.NAME.key``."""
    merged = _merge({k: v for k, v in data.items() if k not in ("variants", "stopping")},
                    overrides)
    known = {(p.key, p.message) for p in problems}
    root = TableReader(merged, file=path, path="")
    root.table("campaign", required=False).string("name", default=path.stem)
    wind = root.table("wind")
    _read_axes(wind)
    physics = job_executor.read_tables(root, wind)
    try:
        root.finish()
    except ConfigError as exc:
        for p in exc.problems:
            if (p.key, p.message) not in known:
                key = f"variants.{vname}.{p.key}" if p.key else f"variants.{vname}"
                problems.append(Problem(p.file or str(path), key, p.message))
    return physics


def _read_stopping(root: TableReader, axes: WindAxes) -> StoppingSettings:
    """The ``[stopping]`` table (optional; problems recorded in ``root``)."""
    table = root.table("stopping", required=False)
    rule = table.string("rule", default="none", choices=STOPPING_RULES)
    minimum = table.integer("min_realisations", default=10, minimum=1)
    rule = rule if rule in STOPPING_RULES else "none"
    minimum = minimum if isinstance(minimum, int) and not isinstance(minimum, bool) else 10
    if rule == "verdict" and minimum > axes.realisations:
        table.error("min_realisations", f"expected at most [wind] realisations "
                    f"({axes.realisations}, the maximum per cell), got {minimum}")
    return StoppingSettings(rule, minimum)


def _read_axes(wind: TableReader) -> WindAxes:
    speeds = wind.number_list("mean_speeds", nonnegative=True, min_length=1)
    intensities = wind.number_list("turbulence_intensities", nonnegative=True, min_length=1)
    realisations = wind.integer("realisations", minimum=1)
    base_seed = wind.integer("base_seed")  # its range: seed_problem below
    crn = wind.boolean("common_random_numbers", default=False)
    # A missing required key comes back as the reader's sentinel (the problem is recorded).
    speeds = speeds if isinstance(speeds, list) else []
    intensities = intensities if isinstance(intensities, list) else []

    # the rules of pantowind.wind, shared with `wind export` (one value each)
    for key, values, rule in (("mean_speeds", speeds, mean_speed_problem),
                              ("turbulence_intensities", intensities, intensity_problem)):
        message = next((m for m in map(rule, values) if m), None)
        if message:
            wind.error(key, f"{message}, got {values!r}")
    _check_distinct(wind, "mean_speeds", speeds, SPEED_KEY_RESOLUTION, "m/s")
    _check_distinct(wind, "turbulence_intensities", intensities, INTENSITY_KEY_RESOLUTION, "")
    if isinstance(base_seed, int) and seed_problem(base_seed):
        wind.error("base_seed", f"{seed_problem(base_seed)}, got {base_seed}")
    if not isinstance(realisations, int):
        realisations = 1
    if not isinstance(base_seed, int):
        base_seed = 0
    return WindAxes(tuple(speeds), tuple(intensities), realisations, base_seed, bool(crn))


def _check_distinct(
    reader: TableReader, key: str, values: list[float], resolution: float, unit: str
) -> None:
    keys = [round(v / resolution) for v in values]
    if len(set(keys)) != len(keys):
        reader.error(
            key,
            f"expected distinct values (at a resolution of {resolution:g} {unit}".rstrip()
            + f"), got {values!r}",
        )


def speed_key(u: float) -> int:
    """Integer key of a wind speed for seeds (1 mm/s resolution)."""
    return int(round(u / SPEED_KEY_RESOLUTION))


def intensity_key(i: float) -> int:
    """Integer key of a turbulence intensity for seeds (1e-6 resolution)."""
    return int(round(i / INTENSITY_KEY_RESOLUTION))

