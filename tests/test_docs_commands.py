"""Every command in README.md and docs/*.md runs as written after ``make install``, from the
repository root.

The docs call the installed tools as ``.venv/bin/pantowind`` and ``.venv/bin/python`` (none of
them activates ``.venv``). This test reads their ```sh and ```python code blocks (and the ``$ ``
lines of plain blocks), runs the cheap commands (``--help``, ``catenary list/show``,
``run --dry-run``, ``wind export``) and the load-only Python statements, and for the rest checks
that every command, option, file and preset they name exists: the click command tree knows the
options, an input file exists in the repository or is written by a documented command.
"""

from __future__ import annotations

import ast
import builtins
import importlib
import importlib.util
import os
import pkgutil
import re
import shlex
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import click
import pytest

import pantowind
from pantowind.cli import main

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

#: Tools installed into .venv by ``make install``: the docs call them by their .venv path.
VENV_TOOLS = ("pantowind", "python", "python3", "dask", "pytest", "ruff")
#: Options whose value is a file or directory that the command writes (all other path-typed
#: parameters are inputs: they must exist, or be written by a documented command).
OUTPUT_OPTIONS = {"--out", "--save", "--pdf", "--csv", "--summary-csv", "--json", "--plot"}
#: Absolute paths a doc may name (a placeholder install, scratch space).
ALLOWED_ABSOLUTE = ("/tmp/", "/dev/", "/path/to/", "/usr/bin/env")
#: Functions whose literal first argument is an input file (or a shipped preset name).
LOADERS = {"load_design", "load_case", "load_campaign", "load_pantograph", "load_turbulence_preset",
           "open_store", "File", "read_csv"}
#: Calls cheap enough to run: they read files and build no model.
CHEAP_CALLS = LOADERS - {"open_store", "File", "read_csv"} | {
    "expand_jobs", "builtin_turbulence_presets", "AssessmentSettings", "LineGrid", "for_catenary"}

#: Builtins a load-only statement may call (no input(), open(), exec()).
SAFE_BUILTINS = {"len", "list", "dict", "tuple", "set", "sorted", "str", "int", "float", "range",
                 "min", "max", "sum"}


@dataclass(frozen=True)
class Block:
    doc: str
    line: int
    lang: str
    text: str

    @property
    def where(self) -> str:
        return f"{self.doc}:{self.line}"


@dataclass(frozen=True)
class Command:
    where: str
    argv: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.where}: {' '.join(self.argv)}"


# ----------------------------------------------------------------------------- reading docs
def code_blocks(text: str, doc: str) -> list[Block]:
    """The fenced code blocks of a markdown text."""
    out = []
    for m in re.finditer(r"^```([\w-]*)[ \t]*\n(.*?)^```", text, re.S | re.M):
        out.append(Block(doc, text[: m.start()].count("\n") + 1, m.group(1), m.group(2)))
    return out


def _strip_redirections(line: str) -> str:
    line = re.sub(r"\d*>&\d+", " ", line)
    return re.sub(r"(?<![\w\"'])(\d*>>?|<)\s*[^\s;&|\"']+", " ", line)


def shell_commands(block: Block) -> list[Command]:
    """The simple commands of a ```sh block (or the ``$ `` lines of a plain one): continuations
    joined, comments, redirections, ``nohup``/``nice``/``VAR=value`` prefixes and shell keywords
    dropped, split at ``;``, ``&&``, ``||``, ``|`` and ``&``."""
    text = block.text.replace("\\\n", " ")
    commands = []
    for k, line in enumerate(text.splitlines()):
        if block.lang not in ("sh", "bash", "shell"):
            if not line.startswith("$ "):
                continue
            line = line[2:]
        lexer = shlex.shlex(_strip_redirections(line), posix=True, punctuation_chars=";&|")
        lexer.whitespace_split = True
        lexer.commenters = "#"
        try:
            tokens = list(lexer)
        except ValueError:  # an unbalanced quote: keep the line's words
            tokens = line.split()
        argv: list[str] = []
        for tok in [*tokens, ";"]:
            if tok and set(tok) <= set(";&|"):
                argv = _drop_prefixes(argv)
                if argv:
                    commands.append(Command(f"{block.where}+{k + 1}", tuple(argv)))
                if argv[:1] == ["ssh"]:  # the remote command, a shell line of its own
                    inner = Block(block.doc, block.line, "sh", argv[-1])
                    commands += [Command(f"{block.where}+{k + 1}", c.argv)
                                 for c in shell_commands(inner)]
                argv = []
            else:
                argv.append(tok)
    return commands


def _drop_prefixes(argv: list[str]) -> list[str]:
    while argv:
        if argv[0] in ("nohup", "time", "exec", "do", "then", "else"):
            argv = argv[1:]
        elif argv[0] == "nice":
            argv = argv[3:] if len(argv) > 1 and argv[1] == "-n" else argv[1:]
        elif re.fullmatch(r"[A-Za-z_]\w*=\S*", argv[0]):
            argv = argv[1:]
        elif argv[0] in ("for", "done", "fi", "if", "while", "source", ".", "export", "kill"):
            return []
        else:
            return argv
    return argv


def all_blocks() -> list[Block]:
    return [b for doc in DOCS
            for b in code_blocks(doc.read_text(), doc.relative_to(ROOT).as_posix())]


def all_commands() -> list[Command]:
    return [c for b in all_blocks() for c in shell_commands(b)]


# ------------------------------------------------------------------------- pantowind commands
def _resolve(argv: tuple[str, ...]) -> tuple[click.Command, list[str], list[str]]:
    cmd: click.Command = main
    names = ["pantowind"]
    rest = list(argv)
    while isinstance(cmd, click.Group) and rest and rest[0] in cmd.commands:
        names.append(rest[0])
        cmd = cmd.commands[rest.pop(0)]
    return cmd, names, rest


def _params(cmd: click.Command, ctx: click.Context) -> list[click.Parameter]:
    return [p for p in cmd.get_params(ctx) if p.name not in ("help", "version")]


def pantowind_outputs(argv: tuple[str, ...]) -> list[str]:
    """The files and directories a pantowind command line writes."""
    cmd, names, rest = _resolve(argv)
    out = []
    for k, tok in enumerate(rest[:-1]):
        if tok in OUTPUT_OPTIONS:
            out.append(rest[k + 1])
    return out


def documented_outputs(commands: list[Command], blocks: list[Block]) -> set[str]:
    """Every file a documented command or snippet writes (so a later command may read it)."""
    out: set[str] = set()
    for c in commands:
        prog, args = c.argv[0], c.argv[1:]
        if prog == ".venv/bin/pantowind":
            out.update(pantowind_outputs(args))
        elif prog == "cp" and len(args) >= 2:
            out.add(args[-1])
    for b in blocks:
        if b.lang == "python":
            for stmt in _python_units(b.text):
                for call in (n for n in ast.walk(stmt) if isinstance(n, ast.Call)):
                    name = _call_name(call)
                    if name.startswith(("save_", "write_")):
                        out.update(_literal_strings(call))
    return {o.rstrip("/") for o in out}


def _is_available(path: str, outputs: set[str]) -> bool:
    p = path.rstrip("/")
    return (ROOT / p).exists() or any(p == o or p.startswith(o + "/") for o in outputs)


def check_pantowind(argv: tuple[str, ...], outputs: set[str]) -> list[str]:
    """Problems of a ``pantowind ...`` command line: unknown command or option, a bad value, a
    missing argument, an input file that neither exists nor is written by a documented command."""
    cmd, names, rest = _resolve(argv)
    if isinstance(cmd, click.Group):
        if rest and not rest[0].startswith("-"):
            return [f"unknown command {' '.join(names[1:] + rest[:1])!r}"]
        return []
    if "--help" in rest:
        return []
    ctx = click.Context(cmd, info_name=names[-1])
    try:
        opts, extra, _ = cmd.make_parser(ctx).parse_args(list(rest))
    except click.UsageError as exc:
        return [f"{' '.join(names)}: {exc.format_message()}"]
    problems = [f"{' '.join(names)}: unexpected argument {a!r}" for a in extra]
    for param in _params(cmd, ctx):
        value = opts.get(param.name)
        if value is None or not isinstance(value, str | list | tuple):
            if isinstance(param, click.Argument) and param.required:
                problems.append(f"{' '.join(names)}: missing argument {param.human_readable_name}")
            continue
        for v in value if isinstance(value, list | tuple) else [value]:
            try:
                if not isinstance(param.type, click.Path):  # paths: checked below
                    param.type.convert(v, param, ctx)
            except click.BadParameter as exc:
                problems.append(f"{' '.join(names)} {param.opts[0]}: {exc.format_message()}")
                continue
            output = isinstance(param, click.Option) and set(param.opts) & OUTPUT_OPTIONS
            if isinstance(param.type, click.Path) and not output and not _is_available(v, outputs):
                problems.append(f"{' '.join(names)}: {v!r} does not exist and no documented "
                                "command writes it")
    if names[1:] == ["validate"] and opts.get("name") not in _validation_names():
        problems.append(f"validate: no validation case {opts.get('name')!r}")
    return problems


def _validation_names() -> list[str]:
    from pantowind.validation import available

    return list(available())


def is_cheap(argv: tuple[str, ...]) -> bool:
    """Commands that simulate nothing (seconds at most): run as written."""
    _, names, rest = _resolve(argv)
    return ("--help" in rest or names[1:] in (["catenary", "list"], ["catenary", "show"],
                                              ["wind", "export"])
            or (names[1:] == ["run"] and "--dry-run" in rest))


# ------------------------------------------------------------------------- other commands
def check_command(c: Command, outputs: set[str]) -> list[str]:
    """Problems of one documented shell command (any program)."""
    prog, args = c.argv[0], c.argv[1:]
    problems = [f"{tok!r}: an absolute path of one machine (use a relative or /path/to/ path)"
                for tok in c.argv if tok.startswith("/") and not tok.startswith(ALLOWED_ABSOLUTE)]
    if prog in VENV_TOOLS:
        return problems + [f"{prog!r} is only on the PATH in an activated .venv: write "
                           f"'.venv/bin/{prog}'"]
    if prog == ".venv/bin/pantowind":
        problems += check_pantowind(args, outputs)
    elif prog in (".venv/bin/python", ".venv/bin/python3"):
        problems += _check_python_command(args)
    elif prog == "make":
        targets = re.findall(r"^([\w-]+):", (ROOT / "Makefile").read_text(), re.M)
        problems += [f"make: no target {t!r}" for t in args if not t.startswith("-")
                     and t not in targets]
    return problems


def _check_python_command(args: tuple[str, ...]) -> list[str]:
    if not args:
        return []
    if args[0] == "-m":
        spec = importlib.util.find_spec(args[1]) if len(args) > 1 else None
        if spec is None or spec.origin is None:
            return [f"python -m: no module {args[1:2]}"]
        source, rest = Path(spec.origin), args[2:]
    else:
        source, rest = ROOT / args[0], args[1:]
        if not source.is_file():
            return [f"python: no script {args[0]!r}"]
    text = source.read_text()
    return [f"{source.relative_to(ROOT)}: no option {opt}" for opt in rest
            if opt.startswith("--") and f'"{opt.split("=")[0]}"' not in text]


# ----------------------------------------------------------------------------- python blocks
def _python_units(text: str) -> list[ast.Module]:
    """The block parsed whole, or statement by statement (API listings mix code with notation
    such as ``store.jobs() -> DataFrame``: a chunk that does not parse is left out)."""
    try:
        return [ast.parse(text)]
    except SyntaxError:
        pass
    units, chunk = [], ""
    for line in text.splitlines():
        chunk += line + "\n"
        depth = sum(chunk.count(o) - chunk.count(c) for o, c in ("()", "[]", "{}"))
        if depth > 0:
            continue
        try:
            units.append(ast.parse(chunk))
        except SyntaxError:
            head = re.match(r"\s*([\w.]+\(.*?\))", chunk)  # "f(x) -> T": its call
            if head:
                try:
                    units.append(ast.parse(head.group(1)))
                except SyntaxError:
                    pass
        chunk = ""
    return units


def _call_name(call: ast.Call) -> str:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


def _literal_strings(call: ast.Call) -> list[str]:
    values = [a for a in call.args] + [k.value for k in call.keywords]
    return [a.value for a in values if isinstance(a, ast.Constant) and isinstance(a.value, str)]


def public_names() -> dict[str, object]:
    """Every name in the ``__all__`` of pantowind and its packages."""
    names: dict[str, object] = {}
    for info in pkgutil.iter_modules(pantowind.__path__, "pantowind."):
        if info.name.rsplit(".", 1)[-1].startswith("_") or not info.ispkg:
            continue
        mod = importlib.import_module(info.name)
        names.update({n: getattr(mod, n) for n in getattr(mod, "__all__", ())})
    return names


def _has_imports(units: list[ast.Module]) -> bool:
    return any(isinstance(n, ast.Import | ast.ImportFrom) for u in units for n in ast.walk(u))


def _defined(tree: ast.AST) -> set[str]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            out.add(node.id)
        elif isinstance(node, ast.alias):
            out.add((node.asname or node.name).split(".")[0])
        elif isinstance(node, ast.FunctionDef | ast.ClassDef):
            out.add(node.name)
    return out


def _check_import(node: ast.Import | ast.ImportFrom) -> list[str]:
    modules = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
    problems = []
    for name in modules:
        top = name.split(".")[0]
        if top == "pantowind" or importlib.util.find_spec(top) is not None:
            try:
                mod = importlib.import_module(name)
            except ImportError as exc:
                problems.append(f"import {name}: {exc}")
                continue
            if isinstance(node, ast.ImportFrom):
                problems += [f"from {name} import {a.name}: no such name" for a in node.names
                             if not hasattr(mod, a.name)]
        elif top.replace("_", "-") not in (ROOT / "pyproject.toml").read_text():
            problems.append(f"import {name}: not installed and not an optional dependency")
    return problems


def check_python(block: Block, outputs: set[str]) -> list[str]:
    """Problems of a ```python block: imports that fail, pantowind names that do not exist,
    calls and standard modules used without their import in a block that has imports, loader
    paths that neither exist nor are written by a documented command."""
    units = _python_units(block.text)
    public = public_names()
    defined = set().union(*(_defined(u) for u in units)) if units else set()
    has_imports = _has_imports(units)
    known = defined | set(dir(builtins))
    problems = []
    for unit in units:
        for node in ast.walk(unit):
            if isinstance(node, ast.Import | ast.ImportFrom):
                problems += _check_import(node)
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                name = node.func.id
                if name not in known and (has_imports or name not in public):
                    problems.append(f"{name}(...) is called but not imported"
                                    + ("" if name in public else " (and no pantowind package "
                                       "exports it)"))
            elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
                base = node.value.id
                if base in sys.stdlib_module_names and base not in known:
                    problems.append(f"{base}.{node.attr}: module {base} is not imported")
                elif (base in public and base not in defined
                      and not hasattr(public[base], node.attr)):
                    problems.append(f"{base}.{node.attr}: no such attribute")
            if isinstance(node, ast.Call) and _call_name(node) in LOADERS:
                problems += [f"{_call_name(node)}({p!r}): neither a file of the repository, a "
                             "shipped preset nor written by a documented command"
                             for p in _literal_strings(node)[:1]
                             if not _is_available(p, outputs) and not _is_preset(node, p)]
    return [f"{block.where}: {p}" for p in dict.fromkeys(problems)]


def _is_preset(call: ast.Call, value: str) -> bool:
    """A shipped preset's name (a loader of names finds it under pantowind/data)."""
    if "/" in value or "." in value or _call_name(call) not in CHEAP_CALLS:
        return False
    return any((ROOT / "pantowind" / "data").rglob(f"{value}.toml"))


def run_cheap_statements(block: Block) -> list[str]:
    """Run, from the repository root, the statements of a ```python block that only import or
    load files (and those that only use what they made); return the errors they raise."""
    units = _python_units(block.text)
    # a block without imports is an API listing: its names are the packages' public ones
    namespace: dict = {} if _has_imports(units) else dict(public_names())
    ran: set[str] = set(namespace)
    errors = []
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        for unit in units:
            for stmt in unit.body:
                if not _runnable(stmt, ran):
                    continue
                try:
                    exec(compile(ast.Module([stmt], []), block.where, "exec"), namespace)
                except Exception as exc:  # noqa: BLE001 - the doc's statement fails: report it
                    errors.append(f"{block.where}: {ast.unparse(stmt)[:80]}: "
                                  f"{type(exc).__name__}: {exc}")
                    continue
                ran |= _defined(stmt)
    finally:
        os.chdir(cwd)
    return errors


def _runnable(stmt: ast.stmt, ran: set[str]) -> bool:
    if isinstance(stmt, ast.Import | ast.ImportFrom):  # an optional extra may be absent
        names = [a.name for a in stmt.names] if isinstance(stmt, ast.Import) else [stmt.module]
        return all(importlib.util.find_spec(n.split(".")[0]) for n in names if n)
    for node in ast.walk(stmt):
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load):
            if node.id not in ran and node.id not in dir(builtins):
                return False
        if isinstance(node, ast.Call):
            name = _call_name(node)
            if name not in CHEAP_CALLS and not (isinstance(node.func, ast.Name)
                                                and name in SAFE_BUILTINS):
                return False
            if any(not (ROOT / p).exists() and ("/" in p or p.endswith(".toml"))
                   for p in _literal_strings(node)[:1]):
                return False
    return True


# ------------------------------------------------------------------------ other doc content
def check_text(doc: str, text: str) -> list[str]:
    """A doc names no file outside the repository: its links and the .md files it mentions."""
    problems = []
    base = (ROOT / doc).parent
    for target in re.findall(r"\]\(([^)#\s]+)", text):
        path = (base / target).resolve()
        if not re.match(r"\w+://", target) and not (
                path.is_relative_to(ROOT.resolve()) and path.exists()):
            problems.append(f"{doc}: link to {target!r}, which does not exist")
    for name in set(re.findall(r"[\w./-]*\b[A-Z][A-Z_]+\.md\b|\bshared/[\w./-]+", text)):
        inside = [p for p in (ROOT / name, ROOT / "docs" / name)
                  if p.resolve().is_relative_to(ROOT.resolve())]
        if not any(p.exists() for p in inside):
            problems.append(f"{doc}: names {name!r}, which is not in the repository")
    return problems


def fingerprint_problems(block: Block) -> list[str]:
    """A printed ``campaign NAME ... fingerprint HEX`` is the fingerprint of the shipped
    campaign file of that name as it is now."""
    from pantowind.campaign import load_campaign

    problems = []
    files = {}
    for path in (ROOT / "campaigns").glob("*.toml"):
        files[tomllib.loads(path.read_text()).get("campaign", {}).get("name", path.stem)] = path
    for name, printed in re.findall(r"campaign (\S+?):?\s+.*?fingerprint ([0-9a-f]{8,})",
                                    block.text):
        if name in files:
            actual = load_campaign(files[name]).fingerprint
            if not actual.startswith(printed):
                problems.append(f"{block.where}: campaign {name} fingerprint {printed} is stale: "
                                f"{files[name].relative_to(ROOT)} gives {actual[:len(printed)]}")
    return problems


def run_command(c: Command, cwd: Path) -> subprocess.CompletedProcess:
    """Run a documented command as written, ``.venv/bin/`` being the running interpreter's."""
    exe = Path(sys.executable).parent / Path(c.argv[0]).name
    return subprocess.run([str(exe), *c.argv[1:]], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


# ------------------------------------------------------------------------------------ tests
@pytest.fixture(scope="module")
def outputs() -> set[str]:
    return documented_outputs(all_commands(), all_blocks())


@pytest.fixture(scope="module")
def root_copy(tmp_path_factory) -> Path:
    """The repository root as a user sees it (links to its files), so that commands write their
    outputs in a scratch directory and not in the working tree."""
    d = tmp_path_factory.mktemp("root")
    for entry in ROOT.iterdir():
        if entry.name not in ("runs", ".git"):
            (d / entry.name).symlink_to(entry)
    return d


def test_every_documented_command_names_what_exists(outputs):
    problems = [f"{c}: {p}" for c in all_commands() for p in check_command(c, outputs)]
    assert not problems, "\n".join(problems)


def test_every_python_block_names_what_exists(outputs):
    problems = [p for b in all_blocks() if b.lang == "python" for p in check_python(b, outputs)]
    assert not problems, "\n".join(problems)


def test_docs_name_no_file_outside_the_repository():
    problems = [p for doc in DOCS
                for p in check_text(doc.relative_to(ROOT).as_posix(), doc.read_text())]
    assert not problems, "\n".join(problems)


def test_printed_fingerprints_are_the_shipped_campaigns():
    problems = [p for b in all_blocks() for p in fingerprint_problems(b)]
    assert not problems, "\n".join(problems)


def test_load_only_python_statements_run():
    errors = [e for b in all_blocks() if b.lang == "python" for e in run_cheap_statements(b)]
    assert not errors, "\n".join(errors)


CHEAP = [c for c in all_commands() if c.argv[0] == ".venv/bin/pantowind" and is_cheap(c.argv[1:])]


@pytest.mark.parametrize("command", CHEAP, ids=[c.where for c in CHEAP])
def test_cheap_commands_run_as_written(command, root_copy):
    r = run_command(command, root_copy)
    assert r.returncode == 0, f"{command}: exit {r.returncode}\n{r.stdout[-2000:]}{r.stderr[-900:]}"


# ------------------------------------------------------------- the checker fails on bad docs
def _problems_of(sh: str) -> list[str]:
    block = Block("bad.md", 1, "sh", sh)
    return [p for c in shell_commands(block) for p in check_command(c, set())]


def test_checker_names_a_missing_file_an_unknown_option_and_a_bare_tool():
    assert _problems_of(".venv/bin/pantowind simulate case.toml --out run.h5") == [
        "pantowind simulate: 'case.toml' does not exist and no documented command writes it"]
    assert _problems_of(".venv/bin/pantowind run campaigns/smoke.toml --dry-rum") == [
        "pantowind run: No such option '--dry-rum'. Did you mean '--dry-run'?"]
    assert _problems_of(".venv/bin/pantowind run campaigns/crosswind.toml --out runs/x") == [
        "pantowind run: 'campaigns/crosswind.toml' does not exist and no documented command "
        "writes it"]
    assert "pantowind run --backend" in _problems_of(
        ".venv/bin/pantowind run campaigns/smoke.toml --backend slurm")[0]
    assert _problems_of(".venv/bin/pantowind catenary shoe benchmark-simple") == [
        "unknown command 'catenary shoe'"]
    assert _problems_of("nohup pantowind status runs/smoke > log 2>&1 &") == [
        "'pantowind' is only on the PATH in an activated .venv: write '.venv/bin/pantowind'"]
    assert _problems_of('ssh host "cd /work/wt15; .venv/bin/dask worker tcp://h:8786"') == [
        "'/work/wt15': an absolute path of one machine (use a relative or /path/to/ path)"]
    assert _problems_of(".venv/bin/python benchmarks/bench_casestudy.py --lenght 300") == [
        "benchmarks/bench_casestudy.py: no option --lenght"]
    assert _problems_of("make smok") == ["make: no target 'smok'"]
    # what a documented command writes may be read by a later one
    block = Block("ok.md", 1, "sh", ".venv/bin/pantowind run campaigns/smoke.toml --out runs/a\n"
                  ".venv/bin/pantowind report runs/a --pdf runs/a/r.pdf\n")
    made = documented_outputs(shell_commands(block), [block])
    assert made == {"runs/a", "runs/a/r.pdf"}
    assert [p for c in shell_commands(block) for p in check_command(c, made)] == []


def test_checker_names_missing_imports_and_files_in_python_blocks():
    bad = Block("bad.md", 1, "python", (
        "from pantowind.assessment import campaign_tables, no_such_name\n"
        "from pantowind.campaign import open_store\n"
        "store = open_store('runs/paper')\n"
        "jobs, summary = campaign_tables(store)\n"
        "verdicts(summary)\n"
        "x = dataclasses.replace(jobs)\n"))
    assert check_python(bad, set()) == [
        "bad.md:1: from pantowind.assessment import no_such_name: no such name",
        "bad.md:1: open_store('runs/paper'): neither a file of the repository, a shipped preset "
        "nor written by a documented command",
        "bad.md:1: verdicts(...) is called but not imported",
        "bad.md:1: dataclasses.replace: module dataclasses is not imported",
    ]
    listing = Block("api.md", 1, "python", "load_case('case.toml')  # -> Case\nno_such_fn(x)\n")
    assert check_python(listing, set()) == [
        "api.md:1: load_case('case.toml'): neither a file of the repository, a shipped preset nor "
        "written by a documented command",
        "api.md:1: no_such_fn(...) is called but not imported (and no pantowind package "
        "exports it)",
    ]
    runs = Block("run.md", 1, "python", "from pantowind.catenary import load_design\n"
                 "design = load_design('no-such-catenary')\n")
    [error] = run_cheap_statements(runs)
    assert error.startswith("run.md:1: design = load_design('no-such-catenary'): ConfigError")


def test_checker_names_outside_files_and_stale_fingerprints():
    assert check_text("docs/x.md", "follow `../shared/docs/PHYSICS.md` and [w](wind.md)") == [
        "docs/x.md: names '../shared/docs/PHYSICS.md', which is not in the repository"]
    assert check_text("docs/x.md", "see [the guide](missing.md)") == [
        "docs/x.md: link to 'missing.md', which does not exist"]
    stale = Block("st.md", 1, "sh", "# campaign smoke  fingerprint 7f25f73a2cf5cd25  pantowind\n")
    [problem] = fingerprint_problems(stale)
    assert problem.startswith("st.md:1: campaign smoke fingerprint 7f25f73a2cf5cd25 is stale: "
                              "campaigns/smoke.toml gives ")
