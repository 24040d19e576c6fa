"""Spectral settings of the crosswind field: dataclass, cited defaults (TOML), `[wind]` reader."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from ..config import TableReader, load_toml
from ..errors import ConfigError, Problem

DATA_DIR = Path(__file__).resolve().parent.parent / "data" / "wind"
GENERATOR_FILE = DATA_DIR / "generator.toml"
TURBULENCE_DIR = DATA_DIR / "turbulence"
GRID_FILE = DATA_DIR / "grid.toml"

COMPONENTS = ("u", "v", "w")
COHERENCE_MODELS = ("separable", "davenport")
METHODS = ("auto", "markov", "circulant", "direct")
AMPLITUDES = ("random_phase", "gaussian")

# Keys of a turbulence preset (pantowind/data/wind/turbulence/*.toml).
TURBULENCE_KEYS = (
    "spectrum",
    "length_scale_u",
    "length_scale_v",
    "length_scale_w",
    "sigma_v_ratio",
    "sigma_w_ratio",
    "coherence",
    "decay_along_track_u",
    "decay_along_track_v",
    "decay_along_track_w",
    "decay_vertical_u",
    "decay_vertical_v",
    "decay_vertical_w",
)
# Keys of the generator defaults (pantowind/data/wind/generator.toml).
GENERATOR_KEYS = (
    "record_duration",
    "time_step",
    "max_frequency",
    "amplitudes",
    "method",
    "common_random_numbers",
)
# Keys of the `[wind]` table that read_wind_settings owns (spectral keys; `turbulence` names the
# preset they default to).
SPECTRAL_KEYS = TURBULENCE_KEYS + GENERATOR_KEYS + ("grid_spacing",)


def builtin_turbulence_presets() -> list[str]:
    """Names of the turbulence presets shipped in ``pantowind/data/wind/turbulence``."""
    return sorted(p.stem for p in TURBULENCE_DIR.glob("*.toml"))


def _preset_path(name_or_path: str | Path) -> Path:
    p = Path(name_or_path)
    if p.suffix == ".toml" or len(p.parts) > 1:
        return p
    candidate = TURBULENCE_DIR / f"{name_or_path}.toml"
    if not candidate.exists():
        raise ConfigError(
            f"unknown turbulence preset {str(name_or_path)!r}: expected one of "
            f"{', '.join(builtin_turbulence_presets())} or a path to a .toml file"
        )
    return candidate


def load_turbulence_preset(name_or_path: str | Path) -> dict[str, Any]:
    """The values of a turbulence preset: a name of ``builtin_turbulence_presets()`` or a path.

    Returns ``{key: value}`` for every key of ``TURBULENCE_KEYS`` (strings for ``spectrum`` and
    ``coherence``, floats otherwise). A preset file holds exactly these keys, each value with its
    source in ``<key>_source`` / ``<key>_note`` entries (and a ``source`` line); anything else, a
    missing key or a value of the wrong type raises :class:`ConfigError` naming the file and key.
    """
    path = _preset_path(name_or_path)
    if not path.is_file():
        return dict(_load_preset(str(path), b""))
    # the content is part of the cache key: an edited file is read again
    return dict(_load_preset(str(path.resolve()), path.read_bytes()))


@lru_cache(maxsize=32)
def _load_preset(path: str, content: bytes) -> tuple[tuple[str, Any], ...]:
    data = load_toml(path)
    root = TableReader(data, file=path, path="")
    values: dict[str, Any] = {}
    for key in TURBULENCE_KEYS:
        if key == "spectrum":
            values[key] = root.string(key, choices=("von_karman",))
        elif key == "coherence":
            values[key] = root.string(key, choices=COHERENCE_MODELS)
        else:
            values[key] = root.number(key, positive=True)
    root.ignore("source", *[k for k in data if k.endswith(("_source", "_note"))])
    root.finish()
    return tuple(values.items())


@lru_cache(maxsize=1)
def generator_defaults() -> dict[str, Any]:
    """Defaults of the record and the generator (``pantowind/data/wind/generator.toml``)."""
    data = load_toml(GENERATOR_FILE)
    missing = [k for k in GENERATOR_KEYS + ("turbulence",) if k not in data]
    if missing:  # a broken installation, not a user error
        raise RuntimeError(f"{GENERATOR_FILE}: missing default(s) {missing}")
    return data


@lru_cache(maxsize=1)
def _defaults() -> dict[str, Any]:
    """The default preset's values and the generator defaults, by key."""
    data = dict(generator_defaults())
    data.update(load_turbulence_preset(data["turbulence"]))
    return data


@lru_cache(maxsize=1)
def grid_defaults() -> dict[str, Any]:
    """Defaults of the four-layer grid (``pantowind/data/wind/grid.toml``)."""
    return load_toml(GRID_FILE)


def _d(name: str) -> Any:
    return field(default_factory=lambda: _defaults()[name])


@dataclass(frozen=True)
class WindSettings:
    """Everything but the mean speed, the intensity and the seed that defines a realisation.

    Defaults come from the default turbulence preset
    (``pantowind/data/wind/turbulence/von-karman-iec-kaimal-ratios.toml``) and from
    ``pantowind/data/wind/generator.toml`` (sources cited there); :func:`read_wind_settings` takes
    them from the preset the ``[wind]`` table names.

    Attributes (SI units):
        length_scale_u/v/w: integral length scales of the von Karman spectra [m].
        sigma_v_ratio, sigma_w_ratio: sigma_v / sigma_u and sigma_w / sigma_u [-].
        coherence: "separable" (exp(-f (C_x|dx| + C_z|dz|) / U)) or "davenport"
            (exp(-f sqrt((C_x dx)^2 + (C_z dz)^2) / U)).
        decay_along_track_*, decay_vertical_*: decay coefficients C_x, C_z per component [-].
        record_duration: length of the periodic record that is synthesised [s] (10 min).
        time_step: sample interval of the record and of the returned field [s].
        max_frequency: highest frequency represented [Hz] (<= 1 / (2 time_step)).
        amplitudes: "random_phase" (deterministic amplitudes) or "gaussian".
        method: "auto", "markov", "circulant" or "direct" (see docs/wind.md).
        common_random_numbers: if true the random phases depend on the seed only (not on U, I).
        grid_spacing: spacing along the track [m] for ``LineGrid.for_catenary`` (the generator
            itself uses the grid it is given).
        duration: length of the window returned [s], starting at t = 0 of the record; None
            returns the whole record. Not read from TOML: the caller sets it to the run's length.
    """

    spectrum: str = _d("spectrum")
    length_scale_u: float = _d("length_scale_u")
    length_scale_v: float = _d("length_scale_v")
    length_scale_w: float = _d("length_scale_w")
    sigma_v_ratio: float = _d("sigma_v_ratio")
    sigma_w_ratio: float = _d("sigma_w_ratio")
    coherence: str = _d("coherence")
    decay_along_track_u: float = _d("decay_along_track_u")
    decay_along_track_v: float = _d("decay_along_track_v")
    decay_along_track_w: float = _d("decay_along_track_w")
    decay_vertical_u: float = _d("decay_vertical_u")
    decay_vertical_v: float = _d("decay_vertical_v")
    decay_vertical_w: float = _d("decay_vertical_w")
    record_duration: float = _d("record_duration")
    time_step: float = _d("time_step")
    max_frequency: float = _d("max_frequency")
    amplitudes: str = _d("amplitudes")
    method: str = _d("method")
    common_random_numbers: bool = _d("common_random_numbers")
    grid_spacing: float = field(default_factory=lambda: float(grid_defaults()["spacing"]))
    duration: float | None = None

    # ---------------------------------------------------------------- derived quantities
    def length_scale(self, component: str) -> float:
        return float(getattr(self, f"length_scale_{component}"))

    def sigma_ratio(self, component: str) -> float:
        return 1.0 if component == "u" else float(getattr(self, f"sigma_{component}_ratio"))

    def decay_along_track(self, component: str) -> float:
        return float(getattr(self, f"decay_along_track_{component}"))

    def decay_vertical(self, component: str) -> float:
        return float(getattr(self, f"decay_vertical_{component}"))

    @property
    def n_record(self) -> int:
        """Samples in the periodic record."""
        return int(round(self.record_duration / self.time_step))

    @property
    def frequency_step(self) -> float:
        """df = 1 / record_duration [Hz]."""
        return 1.0 / (self.n_record * self.time_step)

    @property
    def n_frequencies(self) -> int:
        """Number K of frequencies f_k = k df, k = 1..K (f = 0 and the Nyquist bin are skipped)."""
        k = int(math.floor(self.max_frequency / self.frequency_step + 1e-9))
        return min(k, (self.n_record - 1) // 2)

    def as_attributes(self) -> dict[str, Any]:
        """All settings as plain values (HDF5 attributes); ``duration`` None becomes -1."""
        out = asdict(self)
        if out["duration"] is None:
            out["duration"] = -1.0
        return out

    # ---------------------------------------------------------------- validation
    def problems(self, file: str = "", path: str = "wind") -> list[Problem]:
        """Every inconsistency of these settings, as problems naming the key."""
        out: list[Problem] = []

        def bad(key: str, message: str) -> None:
            out.append(Problem(file, f"{path}.{key}" if path else key, message))

        if self.spectrum != "von_karman":
            bad("spectrum", f"expected 'von_karman', got {self.spectrum!r}")
        if self.coherence not in COHERENCE_MODELS:
            bad("coherence", f"expected one of {COHERENCE_MODELS}, got {self.coherence!r}")
        if self.method not in METHODS:
            bad("method", f"expected one of {METHODS}, got {self.method!r}")
        if self.amplitudes not in AMPLITUDES:
            bad("amplitudes", f"expected one of {AMPLITUDES}, got {self.amplitudes!r}")
        positive = [f"length_scale_{c}" for c in COMPONENTS]
        positive += ["sigma_v_ratio", "sigma_w_ratio", "record_duration", "time_step",
                     "max_frequency"]
        positive += [f"decay_along_track_{c}" for c in COMPONENTS]
        positive += [f"decay_vertical_{c}" for c in COMPONENTS]
        positive += ["grid_spacing"]
        ok = True
        for key in positive:
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int | float) or not (
                math.isfinite(value) and value > 0
            ):
                bad(key, f"expected a positive number, got {value!r}")
                ok = False
        if not isinstance(self.common_random_numbers, bool):
            bad("common_random_numbers",
                f"expected true or false, got {self.common_random_numbers!r}")
        if ok:
            ratio = self.record_duration / self.time_step
            if abs(ratio - round(ratio)) > 1e-6 * ratio:
                bad("record_duration", f"expected a whole number of time steps "
                    f"({self.time_step} s), got {self.record_duration} s")
            nyquist = 0.5 / self.time_step
            if self.max_frequency > nyquist * (1 + 1e-12):
                bad("max_frequency", f"expected <= 1/(2 time_step) = {nyquist:g} Hz (Nyquist), got "
                    f"{self.max_frequency:g} Hz")
            elif self.n_frequencies < 1:
                bad("max_frequency", f"expected >= 1/record_duration = "
                    f"{self.frequency_step:g} Hz, got {self.max_frequency:g} Hz")
        if self.duration is not None:
            d = self.duration
            if not isinstance(d, int | float) or not (math.isfinite(d) and d > 0):
                bad("duration", f"expected a positive number of seconds, got {d!r}")
            elif ok and d > self.record_duration - self.time_step:
                bad("duration", f"the window ({d:g} s) must be shorter than record_duration "
                    f"({self.record_duration:g} s)")
        return out

    def validate(self, file: str = "", path: str = "wind") -> WindSettings:
        """Raise :class:`ConfigError` listing every problem; return self when valid."""
        problems = self.problems(file, path)
        if problems:
            raise ConfigError(problems)
        return self


#: The largest mean wind speed accepted anywhere [m/s]: 10-min means beyond it are a unit
#: mistake (km/h for m/s), not a crosswind to assess.
MAX_MEAN_SPEED = 100.0
#: Seeds (and a campaign's base seed) are integers in [0, SEED_LIMIT).
SEED_LIMIT = 2**63


def mean_speed_problem(u: Any) -> str | None:
    """What is wrong with ``u`` as a 10-min mean wind speed [m/s] (None: nothing); the one rule
    of a campaign's ``mean_speeds`` and of ``wind export --wind-speed``."""
    if not _number(u) or not 0.0 <= u <= MAX_MEAN_SPEED:
        return f"expected mean wind speeds in m/s (0 <= U <= {MAX_MEAN_SPEED:g})"
    return None


def intensity_problem(i: Any) -> str | None:
    """What is wrong with ``i`` as a turbulence intensity sigma_u / U (None: nothing); 0 is a
    run without turbulence (a campaign's I = 0), which has no field to generate."""
    if not _number(i) or not 0.0 <= i < 1.0:
        return "expected fractions 0 <= I < 1 (0.15 for 15 %)"
    return None


def seed_problem(seed: Any) -> str | None:
    """What is wrong with ``seed`` as a seed or base seed (None: nothing)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < SEED_LIMIT:
        return "expected an integer 0 <= seed < 2**63"
    return None


def field_point_problems(mean_speed: Any, turbulence_intensity: Any,
                         seed: Any) -> dict[str, str]:
    """What keeps (U [m/s], I, seed) from being one field's point: the rules of a campaign's
    axes (:func:`mean_speed_problem`, :func:`intensity_problem`, :func:`seed_problem`) and, for a
    field, U > 0 and I > 0. ``{"mean_speed" | "turbulence_intensity" | "seed": message}``."""
    out = {}
    u, i = mean_speed, turbulence_intensity
    message = mean_speed_problem(u) or (None if u > 0 else "expected U > 0 m/s: U = 0 is a run "
                                        "without wind, which has no field")
    if message:
        out["mean_speed"] = message
    message = intensity_problem(i) or (None if i > 0 else "expected I > 0: I = 0 is a run "
                                       "without turbulence, which has no field")
    if message:
        out["turbulence_intensity"] = message
    if seed_problem(seed):
        out["seed"] = seed_problem(seed)
    return out


def line_field_problems(settings: WindSettings, mean_speed: float,
                        spacing: float) -> list[tuple[str, str]]:
    """``(key, message)`` of what keeps ``generate_field`` from drawing a field at the mean speed
    ``mean_speed`` [m/s] on a line grid of ``spacing`` [m] with ``settings`` (valid ones): the
    Markov method with a coherence it is not exact for, and a spacing too coarse for
    ``max_frequency`` (the gust wavelength U / f needs two points). Checked by ``generate_field``
    and, before anything runs, for every mean speed of a campaign."""
    out = []
    method = settings.method
    if method == "auto":
        method = "markov" if settings.coherence == "separable" else "circulant"
    if method == "markov" and settings.coherence != "separable":
        out.append(("wind.method", "method 'markov' is exact only for coherence = 'separable'; "
                    "use 'circulant' or 'direct' for 'davenport'"))
    limit = mean_speed / (2.0 * settings.max_frequency)
    if not out and spacing > limit * (1 + 1e-12):
        out.append(("grid.spacing",
                    f"a spacing of {spacing:g} m cannot resolve max_frequency = "
                    f"{settings.max_frequency:g} Hz at U = {mean_speed:g} m/s: the gust wavelength "
                    f"U/f = {mean_speed / settings.max_frequency:g} m needs spacing <= {limit:g} m "
                    f"(reduce the spacing or wind.max_frequency)"))
    return out


def _number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def read_wind_settings(reader: TableReader) -> WindSettings:
    """Read the spectral keys of a ``[wind]`` table (``reader`` is that table's reader).

    ``turbulence`` names a turbulence preset (``builtin_turbulence_presets()``, or a path to a
    TOML file, relative to the current directory); the turbulence keys default to its values, the
    record and generator keys to ``pantowind/data/wind/generator.toml``. Every key is optional.
    Problems (wrong types, bad values, inconsistent combinations) are added to the reader's
    problem list; the caller's ``finish()`` on the root reader reports them together with any
    unknown key. Other packages may read further keys of the same table before ``finish()``.
    """
    d = dict(_defaults())
    n_before = len(reader.problems)
    name = reader.string("turbulence", generator_defaults()["turbulence"])
    if isinstance(name, str):
        try:
            d.update(load_turbulence_preset(name))
        except ConfigError as exc:
            for p in exc.problems:
                key = reader.key("turbulence")
                message = p.message if not p.key else f"{p.file}: {p.key}: {p.message}"
                reader.problems.append(Problem(reader.file, key, message))
    values: dict[str, Any] = {}
    for key in ("spectrum", "coherence", "amplitudes", "method"):
        choices = {"spectrum": ("von_karman",), "coherence": COHERENCE_MODELS,
                   "amplitudes": AMPLITUDES, "method": METHODS}[key]
        values[key] = reader.string(key, d[key], choices=choices)
    for key in SPECTRAL_KEYS:
        if key in values or key in ("common_random_numbers", "grid_spacing"):
            continue
        values[key] = reader.number(key, float(d[key]), positive=True)
    values["grid_spacing"] = reader.number("grid_spacing", float(grid_defaults()["spacing"]),
                                           positive=True)
    values["common_random_numbers"] = reader.boolean("common_random_numbers",
                                                     d["common_random_numbers"])
    settings = WindSettings(**values)
    if len(reader.problems) == n_before:  # cross-key checks once every single key is valid
        for p in settings.problems(reader.file, reader.path):
            reader.problems.append(p)
    return settings
