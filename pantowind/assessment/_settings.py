"""Assessment settings: the contact-force filter and the acceptance thresholds.

Defaults follow the paper (Sec. 5) and EN 50317/50367 as summarised in ``docs/report.md``:

- contact force low-pass filtered at 20 Hz (EN 50317 "0-20 Hz"), here a digital Butterworth filter
  of order ``filter_order`` applied forwards and backwards (zero phase);
- statistical minimum ``Fm - 3 sigma`` must stay above 0 N;
- statistical maximum ``Fm + 3 sigma`` at most 350 N (TSI Energy above 200 km/h; the paper assumes
  450 N for its 378 km/h case study: set ``stat_max_limit_N = 450`` in the campaign file);
- lateral deviation of the contact point at most 0.45 m (the paper, Sec. 5.3);
- vertical uplift of the pantograph head at most 0.2 m (the paper, Sec. 5.3);
- EN 50367 target mean force for AC lines ``0.00097 v^2 + 70`` N (v in km/h), shown for reference.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..config import TableReader

#: The distribution families of the parametric verdict (``pantowind.assessment._parametric``).
FAMILIES = ("normal", "lognormal", "gumbel")
CONFIDENCE_METHODS = ("wilson", "clopper-pearson")
#: Verdict methods (docs/report.md, "The verdict" and "The parametric verdict").
VERDICT_METHODS = ("binomial", "parametric")
#: Statistics that carry a criterion (pantowind.assessment.criteria), the keys of the
#: per-criterion tables ``[assessment.verdict_methods]`` and ``[assessment.parametric_families]``.
CRITERION_STATISTICS = ("stat_max_N", "stat_min_N", "max_lateral_deviation_m", "max_head_uplift_m")
#: Family of each criterion statistic for the parametric verdict, from the evidence in
#: docs/report.md ("Family per statistic"): Gumbel (largest / smallest extreme value) for the
#: statistical maximum and minimum, the only family whose bound reaches nominal coverage on the
#: 200-realisation cell (the normal bound covers about 0.90); the lateral deviation and the head
#: uplift have none: they stay binomial unless a campaign names one in
#: ``[assessment.parametric_families]``.
DEFAULT_FAMILIES = (
    ("stat_max_N", "gumbel"),
    ("stat_min_N", "gumbel"),
)
#: What the head uplift is measured from (docs/report.md, "Head uplift"): the head's static
#: contact position at the run's start; the contact-wire height at the same x of the catenary
#: without pantograph and without wind; the same under the run's mean wind.
HEAD_UPLIFT_REFERENCES = ("start", "contact_wire_at_rest", "contact_wire_mean_wind")


@dataclass(frozen=True)
class AssessmentSettings:
    """How runs are assessed. Forces in N, lengths in m, frequencies in Hz.

    Attributes
    ----------
    filter_cutoff_hz : cut-off frequency of the contact-force low-pass filter [Hz].
    filter_order : order of the Butterworth design; the filter is applied forwards and backwards,
        so the magnitude response is the design's squared (gain 0.5, -6 dB, at the cut-off).
    stat_min_limit_N : the statistical minimum must be *greater* than this [N].
    stat_max_limit_N : the statistical maximum must not exceed this [N].
    lateral_deviation_limit_m : the maximum |lateral contact position| must not exceed this [m].
    head_uplift_limit_m : the maximum head uplift must not exceed this [m].
    mean_target_a, mean_target_b : EN 50367 target mean force ``a v^2 + b`` [N], v in km/h
        (reference line only, not a pass/fail criterion).
    confidence_level : level of the binomial confidence intervals of exceedance probabilities.
    confidence_method : ``"wilson"`` (score interval) or ``"clopper-pearson"`` (exact).
    verdict_allowed_share : the share of realisations at one (U, I) that may violate a criterion
        for the verdict "acceptable" [-] (docs/report.md, "The verdict").
    verdict_confidence_level : confidence of each one-sided Clopper-Pearson bound the verdict
        rests on [-].
    verdict_method : ``"binomial"`` (the distribution-free rule) or ``"parametric"`` (tolerance
        bound under a fitted family, docs/report.md) for every criterion.
    verdict_methods : per-criterion overrides, ``((statistic, method), ...)``.
    parametric_families : family per criterion statistic, ``((statistic, family), ...)``, one of
        ``pantowind.assessment.FAMILIES``; statistics not named use :data:`DEFAULT_FAMILIES`.
    distribution_check_level : significance of the distribution check that guards the parametric
        verdict; a cell whose realisations it rejects falls back to the binomial rule [-].
    head_uplift_reference : what ``max_head_uplift_m`` is measured from, one of
        :data:`HEAD_UPLIFT_REFERENCES` (default ``"contact_wire_at_rest"``: the contact-wire
        height of the catenary without pantograph and without wind at the head's x, the static
        position EN 50119 and EN 50318 measure uplift from; docs/report.md).
    """

    filter_cutoff_hz: float = 20.0
    filter_order: int = 4
    stat_min_limit_N: float = 0.0
    stat_max_limit_N: float = 350.0
    lateral_deviation_limit_m: float = 0.45
    head_uplift_limit_m: float = 0.2
    mean_target_a: float = 0.00097
    mean_target_b: float = 70.0
    confidence_level: float = 0.95
    confidence_method: str = "wilson"
    verdict_allowed_share: float = 0.05
    verdict_confidence_level: float = 0.95
    head_uplift_reference: str = "contact_wire_at_rest"
    verdict_method: str = "binomial"
    verdict_methods: tuple[tuple[str, str], ...] = ()
    parametric_families: tuple[tuple[str, str], ...] = ()
    distribution_check_level: float = 0.05

    def method_for(self, statistic: str) -> str:
        """The verdict method of the criterion on ``statistic``."""
        return dict(self.verdict_methods).get(statistic, self.verdict_method)

    def family_for(self, statistic: str) -> str:
        """The parametric family of ``statistic`` ("" when it has none)."""
        return {**dict(DEFAULT_FAMILIES), **dict(self.parametric_families)}.get(statistic, "")

    def mean_target_N(self, train_speed_kmh: float) -> float:
        """EN 50367 target mean contact force [N] at ``train_speed_kmh`` [km/h]."""
        return self.mean_target_a * train_speed_kmh**2 + self.mean_target_b


def read_assessment_settings(reader: TableReader) -> AssessmentSettings:
    """Read an ``[assessment]`` table (every key optional, defaults as :class:`AssessmentSettings`).

    ``reader`` reads the table itself, e.g. ``root.table("assessment", required=False)``.
    Problems are recorded in the reader; the caller's ``finish()`` raises them all at once (the
    returned settings are only meaningful when there were none).
    """
    d = AssessmentSettings()
    n_before = len(reader.problems)
    cutoff = reader.number("filter_cutoff_hz", d.filter_cutoff_hz, positive=True)
    order = reader.integer("filter_order", d.filter_order, minimum=1, maximum=10)
    stat_min = reader.number("stat_min_limit_N", d.stat_min_limit_N)
    stat_max = reader.number("stat_max_limit_N", d.stat_max_limit_N, positive=True)
    lateral = reader.number("lateral_deviation_limit_m", d.lateral_deviation_limit_m, positive=True)
    uplift = reader.number("head_uplift_limit_m", d.head_uplift_limit_m, positive=True)
    a = reader.number("mean_target_a", d.mean_target_a, nonnegative=True)
    b = reader.number("mean_target_b", d.mean_target_b, nonnegative=True)
    level = reader.number(
        "confidence_level", d.confidence_level, minimum=0.5, exclusive_maximum=1.0
    )
    method = reader.string("confidence_method", d.confidence_method, choices=CONFIDENCE_METHODS)
    allowed = reader.number("verdict_allowed_share", d.verdict_allowed_share, positive=True,
                            exclusive_maximum=1.0)
    verdict_level = reader.number("verdict_confidence_level", d.verdict_confidence_level,
                                  minimum=0.5, exclusive_maximum=1.0)
    reference = reader.string("head_uplift_reference", d.head_uplift_reference,
                              choices=HEAD_UPLIFT_REFERENCES)
    v_method = reader.string("verdict_method", d.verdict_method, choices=VERDICT_METHODS)
    methods = _per_criterion(reader, "verdict_methods", VERDICT_METHODS)
    families = _per_criterion(reader, "parametric_families", FAMILIES)
    check_level = reader.number("distribution_check_level", d.distribution_check_level,
                                positive=True, exclusive_maximum=0.5)
    if (
        isinstance(stat_min, float)
        and isinstance(stat_max, float)
        and len(reader.problems) == n_before
    ):
        reader.check(
            "stat_max_limit_N",
            stat_max > stat_min,
            f"expected stat_max_limit_N > stat_min_limit_N ({stat_min!r}), got {stat_max!r}",
        )
    return AssessmentSettings(
        filter_cutoff_hz=cutoff,
        filter_order=order,
        stat_min_limit_N=stat_min,
        stat_max_limit_N=stat_max,
        lateral_deviation_limit_m=lateral,
        head_uplift_limit_m=uplift,
        mean_target_a=a,
        mean_target_b=b,
        confidence_level=level,
        confidence_method=method,
        verdict_allowed_share=allowed,
        verdict_confidence_level=verdict_level,
        head_uplift_reference=reference,
        verdict_method=v_method,
        verdict_methods=methods,
        parametric_families=families,
        distribution_check_level=check_level,
    )


def _per_criterion(reader: TableReader, name: str, choices: tuple[str, ...]
                   ) -> tuple[tuple[str, str], ...]:
    """A sub-table ``{criterion statistic = choice}`` as sorted pairs (problems recorded)."""
    if not reader.has(name):
        reader.ignore(name)
        return ()
    table = reader.table(name)
    out = []
    for key in table.data:
        if key not in CRITERION_STATISTICS:
            table.ignore(key)
            table.error(key, f"expected a criterion statistic, one of "
                             f"{', '.join(map(repr, CRITERION_STATISTICS))}")
            continue
        out.append((key, table.string(key, choices=choices)))
    return tuple(sorted(out))


#: Settings that never go into a campaign's fingerprint: they change no job's result, only the
#: verdict, which the report makes from the stored statistics (a job's statistics carry the head
#: uplift from every reference). So one store serves every verdict rule: a sequential campaign's
#: jobs are those of the fixed campaign with the same physics whatever its verdict settings, and
#: ``pantowind report --assessment`` applies other ones to stored runs.
REPORT_ONLY = (
    "verdict_allowed_share",
    "verdict_confidence_level",
    "head_uplift_reference",
    "verdict_method",
    "verdict_methods",
    "parametric_families",
    "distribution_check_level",
)


def fingerprint_form(settings: AssessmentSettings | None) -> Any:
    """The canonical form of ``settings`` for a campaign fingerprint: every field except the
    :data:`REPORT_ONLY` ones."""
    from dataclasses import asdict

    if settings is None:
        return None
    out = {"__type__": type(settings).__name__, **asdict(settings)}
    for key in REPORT_ONLY:
        out.pop(key, None)
    return out
