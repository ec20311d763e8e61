"""The package's layering and size rules, checked on the source (the restructure issue).

- ``lti`` and ``sim`` import nothing of fts above ``errors``/``units``/``_args`` (the argument
  checks, which import only ``errors``);
- ``artefacts`` imports only the base (``errors``, ``units``, ``_version``, ``_files``);
- ``verify`` never imports ``tuning``; ``ident`` never imports ``verify``;
- only ``cli`` and ``workflows`` import ``plots``;
- no command-line flag text outside ``cli``; every ``${name}`` a library message uses is a
  parameter of some command (so the CLI can name its flag) or a known subject;
- no function longer than 80 lines.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "fts_tool"
BASE = {"fts_tool.errors", "fts_tool.units", "fts_tool._version", "fts_tool._args"}
SUBJECTS = {"plant", "controller", "data", "config", "spec"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Absolute fts_tool modules imported anywhere in the file (function level included)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    mod = _module_name(path)
    package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("fts_tool")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("fts_tool"):
                out.add(target)
                out |= {f"{target}.{a.name}" for a in node.names}
    return out


SOURCES = sorted(p for p in PKG.rglob("*.py"))
IMPORTS = {_module_name(p): _imports(p) for p in SOURCES}


def _in(mod: str, pkg: str) -> bool:
    return mod == pkg or mod.startswith(pkg + ".")


def _fts_modules(names: set[str]) -> set[str]:
    """Imported names reduced to the modules that exist (drop imported attributes)."""
    existing = set(IMPORTS)
    out = set()
    for n in names:
        while n and n not in existing:
            n = n.rsplit(".", 1)[0] if "." in n else ""
        if n:
            out.add(n)
    return out


@pytest.mark.parametrize("layer, allowed", [
    ("fts_tool.lti", BASE),
    ("fts_tool.sim", BASE),
    ("fts_tool.artefacts", BASE | {"fts_tool._files"}),
])
def test_low_layers_import_only_the_base(layer, allowed):
    bad = {}
    for mod, names in IMPORTS.items():
        if _in(mod, layer):
            found = {n for n in _fts_modules(names) if not _in(n, layer) and n not in allowed
                     and n != "fts_tool"}
            if found:
                bad[mod] = sorted(found)
    assert not bad, bad


@pytest.mark.parametrize("importer, forbidden", [
    ("fts_tool.verify", "fts_tool.tuning"),
    ("fts_tool.ident", "fts_tool.verify"),
    ("fts_tool.ident", "fts_tool.tuning"),
    ("fts_tool.tuning", "fts_tool.verify"),
])
def test_no_sideways_imports(importer, forbidden):
    bad = [m for m, names in IMPORTS.items() if _in(m, importer)
           and any(_in(n, forbidden) for n in _fts_modules(names))]
    assert not bad, bad


def test_only_cli_and_workflows_import_plots():
    bad = [m for m, names in IMPORTS.items()
           if not any(_in(m, p) for p in ("fts_tool.cli", "fts_tool.workflows",
                                           "fts_tool.plots"))
           and any(_in(n, "fts_tool.plots") for n in _fts_modules(names))]
    assert not bad, bad


def test_numerical_core_never_imports_the_cli_stack():
    bad = []
    for p in SOURCES:
        mod = _module_name(p)
        if _in(mod, "fts_tool.cli"):
            continue
        text = p.read_text(encoding="utf-8")
        if re.search(r"^\s*(import|from)\s+(typer|rich)\b", text, re.M):
            bad.append(mod)
    assert not bad, bad


FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9]*(-[a-z0-9]+)*")


def test_no_flag_text_outside_cli():
    bad = {}
    for p in SOURCES:
        if _in(_module_name(p), "fts_tool.cli"):
            continue
        hits = FLAG.findall(p.read_text(encoding="utf-8"))
        found = [m.group(0) for m in FLAG.finditer(p.read_text(encoding="utf-8"))]
        if hits:
            bad[_module_name(p)] = found
    assert not bad, bad


def _cli_parameters() -> set[str]:
    import inspect

    import fts_tool.cli  # noqa: F401  (registers the commands)
    from fts_tool.cli import app
    from fts_tool.cli.common import FIELD_FLAGS

    names: set[str] = set()
    for cmd in app.registered_commands:
        names |= set(inspect.signature(cmd.callback).parameters)
        names |= set(FIELD_FLAGS.get(cmd.callback.__name__, {}))
    return names


def test_every_message_token_names_a_parameter_or_subject():
    params = _cli_parameters()
    token = re.compile(r"\$\{([A-Za-z_]\w*)\}")
    unknown = {}
    for p in SOURCES:
        if _in(_module_name(p), "fts_tool.cli"):
            continue
        found = set(token.findall(p.read_text(encoding="utf-8"))) - params - SUBJECTS
        found.discard("name")  # the docstring of fts_tool.errors
        if found:
            unknown[_module_name(p)] = sorted(found)
    assert not unknown, unknown


def _docstring_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    first = node.body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
            and isinstance(first.value.value, str):
        return first.end_lineno - first.lineno + 1  # type: ignore[operator]
    return 0


def test_no_function_over_80_lines():
    # code lines: the numpydoc docstring (a Parameters entry per argument) does not count
    long = []
    for p in SOURCES:
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1 - _docstring_lines(node)  # type: ignore[operator]
                if n > 80:
                    long.append(f"{_module_name(p)}.{node.name}: {n} lines")
    assert not long, long
