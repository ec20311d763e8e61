"""Write the API reference pages ``docs/api/<sub-package>.md`` from the docstrings.

Run ``python docs/gen_api.py`` after changing a public docstring or ``__all__``;
``python docs/gen_api.py --check`` (and ``tests/test_api_pages.py``) says whether the committed
pages are up to date.

A page lists the names of a sub-package's ``__all__`` and the names of the flat namespace
``fts_tool`` defined in it (``fts_tool.identify`` is on the ``ident`` page); names defined in
top-level modules (``errors``, ``systems``) are on ``fts_tool.md``. Functions show their
signature and numpydoc sections; pydantic models (the JSON artefacts) a table of their fields
with the unit and description the schema declares; dataclasses a table of their fields.
The text depends only on the source (annotations as written, no memory addresses), so the
pages are the same on every machine.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re
import sys
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from numpydoc.docscrape import NumpyDocString

import fts_tool

DOCS = Path(__file__).resolve().parent
OUT = DOCS / "api"
TOP = "fts_tool"


def _packages() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules(fts_tool.__path__, "fts_tool.")
                  if m.ispkg)


def _page_of(obj: Any, packages: list[str]) -> str:
    module = getattr(obj, "__module__", "") or ""
    for pkg in packages:
        if module == pkg or module.startswith(pkg + "."):
            return pkg
    return TOP


def collect() -> dict[str, list[tuple[str, Any, list[str]]]]:
    """Page -> [(name, object, the public paths it is exported as)], in ``__all__`` order."""
    packages = _packages()
    pages: dict[str, list[tuple[str, Any, list[str]]]] = {}
    where: dict[int, tuple[str, int]] = {}

    def add(page: str, name: str, obj: Any, path: str) -> None:
        key = id(obj)
        if key in where:
            p, i = where[key]
            pages[p][i][2].append(path)
            return
        pages.setdefault(page, []).append((name, obj, [path]))
        where[key] = (page, len(pages[page]) - 1)

    # sub-packages first: a name's page is the sub-package that exports it
    for pkg in packages:
        module = importlib.import_module(pkg)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                add(pkg, name, obj, f"{pkg}.{name}")
    top = importlib.import_module(TOP)
    for name in top.__all__:
        obj = getattr(top, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            add(_page_of(obj, packages), name, obj, f"{TOP}.{name}")
    return pages


def _clean(text: str) -> str:
    """A repr without memory addresses (the page must not depend on the run)."""
    return re.sub(r" at 0x[0-9a-f]+", "", text)


def _annotation(a: Any) -> str:
    if a is inspect.Parameter.empty:
        return ""
    return a if isinstance(a, str) else _clean(inspect.formatannotation(a))


def _signature(name: str, fn: Any) -> str:
    sig = inspect.signature(fn)
    parts, star_done = [], False
    for p in sig.parameters.values():
        if p.kind is p.KEYWORD_ONLY and not star_done:
            parts.append("*")
            star_done = True
        if p.kind is p.VAR_POSITIONAL:
            star_done = True
        prefix = "*" if p.kind is p.VAR_POSITIONAL else "**" if p.kind is p.VAR_KEYWORD else ""
        text = prefix + p.name
        ann = _annotation(p.annotation)
        if ann:
            text += f": {ann}"
        if p.default is not inspect.Parameter.empty:
            text += f" = {_clean(repr(p.default))}"
        parts.append(text)
        if p.kind is p.POSITIONAL_ONLY:
            parts.append("/")
    ret = _annotation(sig.return_annotation)
    return f"{name}({', '.join(parts)})" + (f" -> {ret}" if ret else "")


def _parse(obj: Any) -> NumpyDocString:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return NumpyDocString(inspect.getdoc(obj) or "")


_ROLE = re.compile(r":(?:func|class|meth|mod|attr|data|obj|exc):`~?([^`]+)`")


def _markdown(text: str) -> str:
    """reST inline markup of the docstrings as Markdown: ``x`` -> `x`, :func:`a.b` -> `a.b`
    (`b` with a leading ~)."""
    text = _ROLE.sub(lambda m: "`" + (m.group(1).rsplit(".", 1)[-1] if m.group(0).count("~")
                                      else m.group(1)) + "`", text)
    return text.replace("``", "`")


def _paragraphs(lines: Iterable[str]) -> str:
    return _markdown("\n".join(lines).strip())


def _md_cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _param_list(items: list[Any], named: bool = True) -> list[str]:
    out = []
    for p in items:
        desc = _markdown(" ".join(" ".join(p.desc).split()))
        if named and p.name:
            head = f"`{p.name}`" + (f" : *{p.type}*" if p.type else "")
        else:
            head = f"*{p.type or p.name}*"
        out.append(f"- {head}" + (f" — {desc}" if desc else ""))
    return out


def _sections(doc: NumpyDocString, skip: tuple[str, ...] = ()) -> list[str]:
    out: list[str] = []
    for section, named in (("Parameters", True), ("Attributes", True), ("Returns", True),
                           ("Yields", True), ("Raises", False), ("Warns", False)):
        items = doc[section] if section not in skip else []
        if items:
            out += [f"**{section}**", "", *_param_list(items, named), ""]
    for section in ("Notes", "References", "Examples"):
        text = _paragraphs(doc[section])
        if text:
            out += [f"**{section}**", "", text, ""]
    return out


def _unit(info: Any) -> str:
    extra = getattr(info, "json_schema_extra", None)
    return str(extra.get("unit", "")) if isinstance(extra, dict) else ""


def _default(value: Any, factory: Any) -> str:
    if factory is not None:
        name = getattr(factory, "__name__", "")
        return "(empty)" if name in ("list", "dict", "tuple") else "(computed)"
    return _clean(repr(value))


def _own_annotations(cls: type) -> dict[str, str]:
    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        for k, v in vars(klass).get("__annotations__", {}).items():
            out[k] = v if isinstance(v, str) else _annotation(v)
    return out


def _model_fields(cls: type) -> list[str]:
    """The fields table of a pydantic model (name as in the JSON file)."""
    from pydantic_core import PydanticUndefined

    ann = _own_annotations(cls)
    rows = ["| field | type | default | unit | description |", "|---|---|---|---|---|"]
    for name, info in cls.model_fields.items():  # type: ignore[attr-defined]
        shown = info.alias or name
        required = info.default is PydanticUndefined and info.default_factory is None
        default = "required" if required else _default(info.default, info.default_factory)
        rows.append(f"| `{shown}` | `{_md_cell(ann.get(name, ''))}` | `{_md_cell(default)}` "
                    f"| {_md_cell(_unit(info))} | {_md_cell(_markdown(info.description or ''))} |")
    return rows if len(rows) > 2 else []


def _dataclass_fields(cls: type, doc: NumpyDocString) -> list[str]:
    described = {}
    for section in ("Attributes", "Parameters"):
        for p in doc[section]:
            for n in p.name.split(","):
                described[n.strip()] = _markdown(" ".join(" ".join(p.desc).split()))
    ann = _own_annotations(cls)
    rows = ["| field | type | default | description |", "|---|---|---|---|"]
    for f in dataclasses.fields(cls):
        if f.name.startswith("_"):
            continue
        if f.default is not dataclasses.MISSING:
            default = _default(f.default, None)
        elif f.default_factory is not dataclasses.MISSING:
            default = _default(None, f.default_factory)
        else:
            default = "required"
        rows.append(f"| `{f.name}` | `{_md_cell(ann.get(f.name, ''))}` | `{_md_cell(default)}` "
                    f"| {_md_cell(described.get(f.name, ''))} |")
    return rows if len(rows) > 2 else []


def _members(cls: type) -> list[str]:
    """Public methods and properties defined on the class itself, with their summary."""
    out = []
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        fn = member.fget if isinstance(member, property) else getattr(member, "__func__",
                                                                        member)
        if not (isinstance(member, property) or inspect.isfunction(fn)):
            continue
        summary = _paragraphs(_parse(fn)["Summary"]) if fn.__doc__ else ""
        label = f"`{name}`" if isinstance(member, property) else f"`{name}()`"
        out.append(f"- {label}" + (f" — {' '.join(summary.split())}" if summary else ""))
    return out


def _render(name: str, obj: Any, paths: list[str]) -> list[str]:
    doc = _parse(obj)
    kind = "class" if inspect.isclass(obj) else "function"
    out = [f"### `{name}`", ""]
    also = ", ".join(f"`{p}`" for p in paths)
    out += [f"*{kind}* — {also} (defined in `{obj.__module__}`)", ""]
    if inspect.isfunction(obj):
        out += ["```python", _signature(name, obj), "```", ""]
    for text in (_paragraphs(doc["Summary"]), _paragraphs(doc["Extended Summary"])):
        if text:
            out += [text, ""]
    if inspect.isclass(obj):
        is_model = hasattr(obj, "model_fields")
        rows = (_model_fields(obj) if is_model else
                _dataclass_fields(obj, doc) if dataclasses.is_dataclass(obj) else [])
        # a dataclass's Attributes/Parameters are the descriptions of its fields table
        sections = _sections(doc, ("Attributes", "Parameters") if rows and not is_model
                             else ())
        if rows:
            out += ["**Fields**", "", *rows, ""]
        out += sections
        members = _members(obj)
        if members:
            out += ["**Methods and properties**", "", *members, ""]
    else:
        out += _sections(doc)
    return out


def render_pages() -> dict[str, str]:
    """File name (in ``docs/api``) -> page text, for every page."""
    pages = collect()
    out = {}
    for page in sorted(pages):
        module = importlib.import_module(page)
        head = _paragraphs(_parse(module)["Summary"] + [""] +
                           _parse(module)["Extended Summary"])
        lines = [f"# `{page}`", "",
                 "<!-- generated by docs/gen_api.py from the docstrings; do not edit -->", "",
                 head, "", "[All API pages](../api.md#reference-pages)", ""]
        entries = pages[page]
        if page == TOP:
            lines += _flat_index(pages)
        lines += ["| name | summary |", "|---|---|"]
        for name, obj, _ in entries:
            summary = " ".join(_paragraphs(_parse(obj)["Summary"]).split())
            lines.append(f"| [`{name}`](#{name.lower()}) | {_md_cell(summary)} |")
        lines.append("")
        for name, obj, paths in entries:
            lines += _render(name, obj, paths)
        text = "\n".join(lines)
        out[f"{page.removeprefix('fts_tool.')}.md" if page != TOP else "fts_tool.md"] = (
            re.sub(r"\n{3,}", "\n\n", text).rstrip() + "\n")
    return out


def _flat_index(pages: dict) -> list[str]:
    """Every name of ``fts_tool.__all__`` with a link to the page that documents it (most
    are defined in sub-packages, so this page alone would not show ``tune_pid``)."""
    import fts_tool

    where = {}
    for page, entries in pages.items():
        file = "" if page == TOP else f"{page.removeprefix('fts_tool.')}.md"
        for name, obj, _ in entries:
            where.setdefault(id(obj), (file, name))
    rows = ["## Every name of `fts_tool`", "", "| name | documented on |", "|---|---|"]
    for name in fts_tool.__all__:
        obj = getattr(fts_tool, name)
        if id(obj) not in where:
            continue
        file, anchor = where[id(obj)]
        page_name = file.removesuffix(".md") or "this page"
        rows.append(f"| [`fts_tool.{name}`]({file}#{anchor.lower()}) | {page_name} |")
    return rows + [""]


def stale_pages() -> list[str]:
    """Pages whose committed text differs from the docstrings (or that should not exist)."""
    want = render_pages()
    have = {p.name for p in OUT.glob("*.md")}
    bad = [n for n, text in want.items()
           if not (OUT / n).is_file() or (OUT / n).read_text(encoding="utf-8") != text]
    return sorted(bad + [n for n in have - set(want)])


def main(argv: list[str]) -> int:
    """Write the pages, or with ``--check`` list the stale ones (exit 1 if any)."""
    if "--check" in argv:
        bad = stale_pages()
        for n in bad:
            sys.stdout.write(f"docs/api/{n} is not up to date: run python docs/gen_api.py\n")
        return 1 if bad else 0
    OUT.mkdir(exist_ok=True)
    want = render_pages()
    for old in OUT.glob("*.md"):
        if old.name not in want:
            old.unlink()
    for n, text in want.items():
        (OUT / n).write_text(text, encoding="utf-8")
    sys.stdout.write(f"wrote {len(want)} pages to docs/api/\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
