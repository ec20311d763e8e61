"""Every public function and class has a numpydoc docstring (issue 27, item 2).

Public = each name in ``__all__`` of :mod:`fts_tool` and of every sub-package that declares
one, and every module-level function and class without a leading underscore defined in a
module without one (found by walking the package, so a new module or a new name is checked
without editing this file). The command modules of :mod:`fts_tool.cli` are left out: their
public names are the commands, whose docstrings are typer's ``--help`` text (the commands are
documented in docs/); their shared helpers, :mod:`fts_tool.cli.common`, are checked.
A function needs a summary, a ``Parameters`` section naming every parameter of its signature
(and no parameter it does not have), a ``Returns`` (or ``Yields``) section unless it is
annotated ``-> None``, and a ``Raises`` section when its own code raises. A class needs a
summary. Parsing is numpydoc's own (``numpydoc.docscrape``), so a section numpydoc cannot
read fails too.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import textwrap
import warnings
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from numpydoc.docscrape import NumpyDocString

import fts_tool


def public_packages() -> list[str]:
    """fts_tool and its sub-packages (those that declare ``__all__`` contribute names)."""
    subs = sorted(m.name for m in pkgutil.iter_modules(fts_tool.__path__, "fts_tool.")
                  if m.ispkg)
    return ["fts_tool", *subs]


def public_modules() -> list[str]:
    """Every module of fts_tool whose dotted name has no part with a leading underscore,
    outside the command-line adapters."""
    mods = []
    for m in pkgutil.walk_packages(fts_tool.__path__, "fts_tool."):
        parts = m.name.split(".")[1:]
        # the command modules' public names are the typer commands (--help text); the
        # shared CLI helpers (fts_tool.cli.common) are documented like the library
        if any(p.startswith("_") for p in parts) or (parts[0] == "cli"
                                                     and m.name != "fts_tool.cli.common"):
            continue
        mods.append(m.name)
    return sorted(mods)


def public_objects() -> Iterator[tuple[str, Any]]:
    """(dotted public name, object) of every public function and class, each object once
    (under the first name that exports it: a package's ``__all__``, else its module)."""
    seen: set[int] = set()
    for pkg in public_packages():
        module = importlib.import_module(pkg)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)) or id(obj) in seen:
                continue
            seen.add(id(obj))
            yield f"{pkg}.{name}", obj
    for modname in public_modules():
        module = importlib.import_module(modname)
        for name, obj in vars(module).items():
            if name.startswith("_") or id(obj) in seen:
                continue
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if getattr(obj, "__module__", None) != modname:  # imported, checked where defined
                continue
            seen.add(id(obj))
            yield f"{modname}.{name}", obj


def _parse(doc: str) -> tuple[NumpyDocString | None, str]:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return NumpyDocString(doc), ""
        except Exception as err:  # numpydoc raises ValueError or warns on a bad section
            return None, f"numpydoc cannot parse it ({err})"


def _documented_names(parsed: NumpyDocString, section: str) -> set[str]:
    # "a, b : float" documents a and b; "*args" / "**kwargs" are written with their stars
    return {n.strip().lstrip("*") for p in parsed[section] for n in p.name.split(",")
            if n.strip()}


def _raises_itself(fn: Callable[..., Any]) -> bool:
    """Whether the function's own source has a ``raise`` of an exception (a bare re-raise
    does not count: it passes on what something else raised)."""
    try:
        src = textwrap.dedent(inspect.getsource(fn))
    except (OSError, TypeError):
        return False
    tree = ast.parse(src)
    return any(isinstance(n, ast.Raise) and n.exc is not None for n in ast.walk(tree))


def docstring_problems(obj: Any) -> list[str]:
    """What the docstring of a public function or class lacks (empty: nothing)."""
    doc = inspect.getdoc(obj) if obj.__doc__ else None
    if not doc:
        return ["no docstring"]
    parsed, why = _parse(doc)
    if parsed is None:
        return [why]
    problems = []
    if not "".join(parsed["Summary"]).strip():
        problems.append("no summary line")
    if inspect.isclass(obj):
        return problems
    sig = inspect.signature(obj)
    params = [p for p in sig.parameters if p not in ("self", "cls")]
    documented = _documented_names(parsed, "Parameters")
    missing = [p for p in params if p not in documented]
    if missing:
        problems.append(f"Parameters section does not name {', '.join(missing)}")
    extra = sorted(documented - set(params))
    if extra:
        problems.append(f"Parameters section names {', '.join(extra)}, not in the signature")
    returns_none = sig.return_annotation in (None, "None")
    if not returns_none and not (parsed["Returns"] or parsed["Yields"]):
        problems.append("no Returns section")
    if _raises_itself(obj) and not parsed["Raises"]:
        problems.append("raises but has no Raises section")
    return problems


OBJECTS = list(public_objects())


def test_the_public_api_is_found() -> None:
    names = {n for n, _ in OBJECTS}
    # one name of each kind from the flat namespace and from sub-packages' __all__
    assert {"fts_tool.identify", "fts_tool.tune_pid", "fts_tool.Plant",
            "fts_tool.lti.frequency_grid", "fts_tool.io.read_toml"} <= names
    # and module-level names no __all__ exports, down to the FE sub-package
    assert {"fts_tool.ident.vectfit.vector_fit", "fts_tool.mechanism.fe.solve.lowest_modes",
            "fts_tool.workflows.reproduction.control.hurwitz_interval"} <= names
    assert "fts_tool.cli.common.boundary" in names
    assert not any(n.endswith("_cmd") for n in names)
    assert len(OBJECTS) > 500


@pytest.mark.parametrize("name,obj", OBJECTS, ids=[n for n, _ in OBJECTS])
def test_public_docstring(name: str, obj: Any) -> None:
    problems = docstring_problems(obj)
    assert not problems, f"{name}: " + "; ".join(problems)


# the checker itself: each of these must be caught


def _no_doc(a: int) -> int:
    return a


def _no_parameters(a: int, b: int = 0) -> int:
    """Sum of a and b."""
    return a + b


def _one_missing(a: int, *, scale: float = 1.0) -> float:
    """Scaled a.

    Parameters
    ----------
    a : int
        The value.

    Returns
    -------
    float
        a times scale.
    """
    return a * scale


def _stale(a: int) -> int:
    """Double a.

    Parameters
    ----------
    a, b : int
        Values (b was removed from the signature).

    Returns
    -------
    int
        2 a.
    """
    return 2 * a


def _no_returns(a: int) -> int:
    """Double a.

    Parameters
    ----------
    a : int
        The value.
    """
    return 2 * a


def _no_raises(a: int) -> int:
    """Checked a.

    Parameters
    ----------
    a : int
        The value.

    Returns
    -------
    int
        a.
    """
    if a < 0:
        raise ValueError("negative")
    return a


def _complete(a: int, *args: int, **kwargs: int) -> int:
    """Checked sum.

    Parameters
    ----------
    a : int
        The first value.
    *args : int
        More values.
    **kwargs : int
        Named values.

    Returns
    -------
    int
        The sum.

    Raises
    ------
    ValueError
        a is negative.
    """
    if a < 0:
        raise ValueError("negative")
    return a + sum(args) + sum(kwargs.values())


def _nothing_returned(path: str) -> None:
    """Do nothing with a path.

    Parameters
    ----------
    path : str
        Ignored.
    """


@pytest.mark.parametrize("fn,expected", [
    (_no_doc, "no docstring"),
    (_no_parameters, "Parameters section does not name a, b"),
    (_one_missing, "Parameters section does not name scale"),
    (_stale, "Parameters section names b, not in the signature"),
    (_no_returns, "no Returns section"),
    (_no_raises, "raises but has no Raises section"),
])
def test_checker_catches(fn: Callable[..., Any], expected: str) -> None:
    assert expected in docstring_problems(fn)


def test_checker_passes_a_complete_docstring() -> None:
    assert docstring_problems(_complete) == []
    assert docstring_problems(_nothing_returned) == []
