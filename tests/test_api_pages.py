"""The API reference pages docs/api/*.md are those docs/gen_api.py writes from the current
docstrings, and docs/api.md links every one (issue 27, item 2)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[1]


def _generator() -> ModuleType:
    spec = importlib.util.spec_from_file_location("gen_api", ROOT / "docs" / "gen_api.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_pages_are_up_to_date() -> None:
    stale = _generator().stale_pages()
    assert not stale, (f"docs/api/ is not up to date ({', '.join(stale)}): run "
                       "python docs/gen_api.py and commit the pages")


def test_api_md_links_every_page() -> None:
    pages = set(_generator().render_pages())
    linked = set(re.findall(r"\]\(api/([\w.]+\.md)\)",
                            (ROOT / "docs" / "api.md").read_text(encoding="utf-8")))
    assert pages <= linked, f"docs/api.md does not link {sorted(pages - linked)}"


def test_a_page_says_what_the_docstring_says() -> None:
    # the generator's output, read back: a parameter of a known function with its unit
    text = (ROOT / "docs" / "api" / "lti.md").read_text(encoding="utf-8")
    section = text.split("### `frequency_grid`", 1)[1].split("\n### ", 1)[0]
    assert "frequency_grid(f_min_hz: float, f_max_hz: float, n: int" in section
    assert "`per_mode` : *int*" in section
    assert "rad/s" in section
