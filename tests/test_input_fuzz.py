"""Malformed input files: every shipped TOML file with each table and key dropped in turn, each
value given a wrong type, NaN, inf or an empty list; empty, truncated, binary files through the CLI.

Every case must either be accepted (a dropped key with a default, a list of another length) or
raise a ConfigError whose problems name the mutated file and key, one message per problem; never
any other exception. The loaders are the ones the CLI commands call (``load_campaign`` for
``pantowind run``, ``load_case`` for ``simulate``, ``load_design`` for ``catenary show``, ...);
the file-level faults go through the CLI itself (click's CliRunner, in-process, no simulation).
"""

from __future__ import annotations

import copy
import math
import re
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from pantowind.aerodynamics import load_cylinder_drag, load_section_coefficients
from pantowind.campaign import load_campaign
from pantowind.catenary import load_design
from pantowind.cli import main
from pantowind.config import is_doc_key
from pantowind.dynamics import load_pantograph
from pantowind.dynamics.case import load_case
from pantowind.errors import ConfigError
from pantowind.validation import load_reference
from pantowind.wind import load_turbulence_preset

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "pantowind" / "data"

# Files that are not input files: package defaults read by the wind package (their keys reach the
# user as the [wind] keys, fuzzed below through von_karman.toml).
NOT_INPUT = {DATA / "wind" / "grid.toml"}


def _kind(path: Path, data: dict[str, Any]) -> str:
    """Which reader a shipped file belongs to."""
    if path.parent == DATA / "wind":
        return "wind"
    if path.parent == DATA / "wind" / "turbulence":
        return "turbulence"
    if set(data) == {"variants"}:
        return "variants"
    if set(data) == {"assessment"}:
        return "assessment"
    if "campaign" in data or "wind" in data and "mean_speeds" in data.get("wind", {}):
        return "campaign"
    if "geometry" in data:
        return "design"
    if "masses" in data:
        return "pantograph"
    if "row" in data:
        return "reference"
    if "model" in data:
        return "case"
    if "drag" in data and "reynolds" in data["drag"]:
        return "cylinder"
    if "drag" in data or "lift" in data:
        return "section"
    raise AssertionError(f"{path}: no reader known for this file; add it to _kind()")


def tomllib_loads(text: str) -> dict[str, Any]:
    import tomllib

    return tomllib.loads(text)


def _smoke_with(path: Path, tables: dict[str, Any]) -> Any:
    """The smoke campaign with ``tables`` added (e.g. a docs fragment of [variants.*] tables)."""
    smoke = tomllib_loads((REPO / "campaigns" / "smoke.toml").read_text())
    campaign = path.with_name("as-campaign.toml")
    campaign.write_text(dumps({**smoke, **tables}))
    return load_campaign(campaign)


def _wind_loader(path: Path) -> Any:
    """A wind settings file: its keys as the [wind] table of the smoke campaign."""
    import tomllib

    table = tomllib.loads(path.read_text())
    smoke = tomllib.loads((REPO / "campaigns" / "smoke.toml").read_text())
    smoke["wind"] = {**smoke["wind"], **table}
    campaign = path.with_name("as-campaign.toml")
    campaign.write_text(dumps(smoke))
    return load_campaign(campaign)


def _assessment_loader(path: Path) -> Any:
    """An ``[assessment]`` example: read as the smoke campaign's ``[assessment]`` table."""
    import tomllib

    smoke = tomllib.loads((REPO / "campaigns" / "smoke.toml").read_text())
    smoke["assessment"] = tomllib.loads(path.read_text())["assessment"]
    campaign = path.with_name("as-campaign.toml")
    campaign.write_text(dumps(smoke))
    return load_campaign(campaign)


LOADERS: dict[str, Callable[[Path], Any]] = {
    "assessment": _assessment_loader,
    "campaign": load_campaign,
    "case": load_case,
    "design": lambda p: load_design(str(p)),
    "pantograph": load_pantograph,
    "reference": load_reference,
    "section": load_section_coefficients,
    "cylinder": load_cylinder_drag,
    "wind": _wind_loader,
    "turbulence": load_turbulence_preset,
    "variants": lambda p: _smoke_with(p, tomllib_loads(p.read_text())),
}


def shipped_files() -> list[Path]:
    files = sorted((REPO / "campaigns").glob("*.toml")) + sorted(DATA.rglob("*.toml"))
    return [p for p in files if p not in NOT_INPUT]


# ------------------------------------------------------------------------------- TOML writing
def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _value(k)


def dumps(data: dict[str, Any], prefix: str = "") -> str:
    """A small TOML writer (tables, arrays of tables, scalars, lists, inline tables)."""
    lines = []
    tables = []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v, True))
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    out = "\n".join(lines) + "\n"
    for k, v, is_array in tables:
        name = f"{prefix}{_key(k)}"
        for item in (v if is_array else [v]):
            out += f"\n[[{name}]]\n" if is_array else f"\n[{name}]\n"
            out += dumps(item, prefix=f"{name}.")
    return out


# ------------------------------------------------------------------------------- mutations
def _paths(data: dict[str, Any], prefix: tuple = ()) -> Iterator[tuple[tuple, Any]]:
    """(path, value) of every table, array entry and key that is not a documentation key."""
    for k, v in data.items():
        if is_doc_key(k):
            continue
        path = prefix + (k,)
        yield path, v
        if isinstance(v, dict):
            yield from _paths(v, path)
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for i, item in enumerate(v):
                yield from _paths(item, path + (i,))


def dotted(path: tuple) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out


def _wrong(v: Any) -> list[tuple[str, Any]]:
    """(label, replacement) values of the wrong type or shape for ``v``; all must be refused."""
    if isinstance(v, bool):
        return [("string for a boolean", "yes")]
    if isinstance(v, int | float):
        return [("string for a number", "12"), ("nan", math.nan), ("inf", math.inf),
                ("list for a number", [1.0])]
    if isinstance(v, str):
        return [("number for a string", 1)]
    if isinstance(v, dict):
        return [("number for a table", 1)]
    if isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
        return [("number for an array of tables", 1)]
    if isinstance(v, list):
        if all(isinstance(x, str) for x in v):
            return [("number for a list", 1), ("list of numbers for strings", [1])]
        wrong = [("number for a list", 1.0), ("strings in a list of numbers", ["a"] * len(v))]
        if any(isinstance(x, float) for x in v):
            wrong.append(("nan in a list", [math.nan] * len(v)))
        return wrong
    return []


def _set(data: dict, path: tuple, value: Any, drop: bool = False) -> dict:
    out = copy.deepcopy(data)
    node = out
    for part in path[:-1]:
        node = node[part]
    if drop:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return out


def mutations(data: dict[str, Any]) -> Iterator[tuple[str, tuple, dict, bool]]:
    """(label, path, mutated data, must_refuse)."""
    for path, v in list(_paths(data)):
        if isinstance(path[-1], int):
            continue
        yield "dropped", path, _set(data, path, None, drop=True), False
        for label, value in _wrong(v):
            yield label, path, _set(data, path, value), True
        if isinstance(v, list) and v and not all(isinstance(x, dict) for x in v):
            yield "empty list", path, _set(data, path, []), False
            yield "last value dropped", path, _set(data, path, v[:-1]), False


def _copy_with_siblings(path: Path, tmp: Path) -> Path:
    """Copy the file and its sibling TOML files (relative references) into ``tmp``."""
    for sibling in path.parent.glob("*.toml"):
        shutil.copy(sibling, tmp / sibling.name)
    return tmp / path.name


def _check_refusal(exc: ConfigError, file: Path, key: str, label: str) -> None:
    problems = exc.problems
    assert problems, f"{label} {key}: ConfigError without problems"
    assert len(set(problems)) == len(problems), f"{label} {key}: repeated message {problems}"
    for p in problems:
        assert p.file, f"{label} {key}: a problem without its file: {p}"
    named = [p for p in problems if Path(p.file) == file and (
        not key or p.key == key or p.key.startswith(key + ".") or p.key.startswith(key + "[")
        or key.startswith(p.key + ".") and "missing table" in p.message)]
    assert named, f"{label} {key}: no problem names {file.name} [{key}]: {problems}"


FILES = shipped_files()


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(REPO)) for p in FILES])
def test_every_key_dropped_or_of_the_wrong_type(path, tmp_path, monkeypatch):
    import tomllib

    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR", raising=False)
    data = tomllib.loads(path.read_text())
    kind = _kind(path, data)
    load = LOADERS[kind]
    target = _copy_with_siblings(path, tmp_path)
    reported_file = target.with_name("as-campaign.toml") if kind == "wind" else target
    target.write_text(dumps(data))
    load(target)  # the unmodified file (through the writer) is accepted
    n_refused = n_accepted = 0
    for label, key_path, mutated, must_refuse in mutations(data):
        target.write_text(dumps(mutated))
        key = ("wind." if kind == "wind" else "") + dotted(key_path)
        try:
            load(target)
        except ConfigError as exc:
            # a removal or a change of length may be refused by a rule about another key
            _check_refusal(exc, reported_file, key if must_refuse else "", label)
            n_refused += 1
            continue
        assert not must_refuse, f"{path.name}: {label} at [{key}] was accepted"
        n_accepted += 1
    assert n_refused > 0


# ------------------------------------------------------------------------------- the CLI
SMOKE = REPO / "campaigns" / "smoke.toml"


def _commands(bad: Path, tmp: Path) -> list[tuple[str, list[str]]]:
    return [
        ("campaign", ["run", str(bad), "--dry-run", "--out", str(tmp / "store")]),
        ("campaign", ["run", str(bad), "--out", str(tmp / "store"), "-j", "1", "--no-progress"]),
        ("case", ["simulate", str(bad), "--out", str(tmp / "run.h5"), "--no-progress"]),
        ("design", ["catenary", "show", str(bad)]),
        ("assessment", ["report", str(tmp / "store"), "--assessment", str(bad)]),
        ("validation", ["validate", str(bad), "--no-progress"]),
        ("wind", ["wind", "export", str(bad), "--wind-speed", "20", "--ti", "0.1", "--seed", "1",
                  "--out", str(tmp / "wind.h5")]),
    ]


def _faulty_files(tmp: Path) -> dict[str, Path | None]:
    text = SMOKE.read_text()
    files = {
        "empty": "",
        "truncated": text[: text.index("mean_speeds = [") + 20],  # inside a list
        "not TOML": "this is not = = TOML\n",
        "binary": b"\x89HDF\r\n\x1a\n\x00\xff\xfe",
        "comments only": "# nothing here\n",
        "a table of the wrong type": "model = 3\n",
    }
    out: dict[str, Path | None] = {}
    for name, content in files.items():
        p = tmp / f"{name.replace(' ', '-')}.toml"
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)
        out[name] = p
    out["a directory"] = tmp / "a-directory.toml"
    out["a directory"].mkdir()
    out["missing"] = tmp / "missing.toml"
    return out


def test_faulty_files_through_every_command_exit_2_without_traceback(tmp_path, monkeypatch):
    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR", raising=False)
    monkeypatch.chdir(tmp_path)
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    work = tmp_path / "work"
    work.mkdir()
    runner = CliRunner()
    for fault, bad in _faulty_files(inputs).items():
        for kind, args in _commands(bad, work):
            result = runner.invoke(main, args)
            where = f"{fault} file as {kind} ({' '.join(args[:2])})"
            assert isinstance(result.exception, SystemExit), (where, result.exception)
            assert result.exit_code == 2, (where, result.output)
            lines = [ln for ln in result.output.splitlines() if ln.strip()]
            # pantowind's messages, or click's usage error for a path of the wrong kind
            usage = lines and lines[0].startswith("Usage:")
            assert lines and (usage or all(ln.startswith("error: ") for ln in lines)), lines
            assert any(bad.name in ln for ln in lines), (where, lines)
            assert "Traceback" not in result.output
            assert sorted(p.name for p in work.iterdir()) == [], (where, "wrote something")
            assert sorted(p.name for p in tmp_path.iterdir()) == ["inputs", "work"], where


def test_missing_tables_and_keys_of_a_campaign_one_message_each(tmp_path, monkeypatch):
    """The keys without defaults, each named once (no follow-up message about the same key)."""
    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR", raising=False)
    path = tmp_path / "c.toml"
    path.write_text("[campaign]\nname = 'x'\n")
    with pytest.raises(ConfigError) as info:
        load_campaign(path)
    keys = [p.key for p in info.value.problems]
    assert len(keys) == len(set(keys)), keys
    for key in ("wind", "model", "model.catenary", "model.pantographs", "model.train_speed_kmh",
                "wind.mean_speeds", "wind.turbulence_intensities", "wind.realisations",
                "wind.base_seed"):
        assert key in keys, (key, keys)
    assert {p.file for p in info.value.problems} == {str(path)}


# ------------------------------------------------------------------------------- docs examples
def _doc_examples() -> list[tuple[str, int, str]]:
    out = []
    for doc in sorted((REPO / "docs").glob("*.md")):
        text = doc.read_text()
        for m in re.finditer(r"^```toml\n(.*?)^```", text, flags=re.S | re.M):
            out.append((doc.name, text[: m.start()].count("\n") + 1, m.group(1)))
    return out


DOC_EXAMPLES = _doc_examples()


@pytest.mark.parametrize("doc,line,block", DOC_EXAMPLES,
                         ids=[f"{d}:{n}" for d, n, _ in DOC_EXAMPLES])
def test_docs_toml_examples_are_accepted_by_their_reader(doc, line, block, tmp_path, monkeypatch):
    import tomllib

    monkeypatch.delenv("PANTOWIND_CAMPAIGN_EXECUTOR", raising=False)
    data = tomllib.loads(block)
    path = tmp_path / "example.toml"
    path.write_text(block)
    kind = _kind(path, data)
    LOADERS[kind](path)  # raises ConfigError naming any key the reader does not know


def test_docs_have_toml_examples():
    assert len(DOC_EXAMPLES) >= 2
