"""``fts reproduce --check/--write`` find docs/reproduction.md in the working directory (the
repository root), not inside the installed package, and a missing file is an error (exit 2),
not a "stale" one (issue 27)."""

from __future__ import annotations

from pathlib import Path

import pytest

from fts_tool.workflows import reproduce as rep
from fts_tool.workflows.reproduction import Row, Section

from ..conftest import one_line_error, run_fts


@pytest.fixture
def quick_table(monkeypatch):
    """A one-row table instead of the minute-long computation of the real one."""
    sections = [Section("s", [Row("a", "1", "1", "reproduced")])]
    monkeypatch.setattr(rep, "compute_sections", lambda: sections)
    from fts_tool.cli.reproduce import WRITE_COMMAND
    return rep.render(sections, WRITE_COMMAND)


def test_check_without_docs_in_the_working_directory_says_where_it_looked(tmp_path,
                                                                          quick_table):
    r = run_fts("reproduce", "--check", cwd=tmp_path)
    assert r.code == 2 and r.stdout == "" and one_line_error(r)
    assert f"no docs/reproduction.md in {tmp_path}: run from the repository root" in r.stderr
    assert "stale" not in r.stderr
    assert not (tmp_path / "docs").exists()


def test_write_without_docs_changes_nothing(tmp_path, quick_table):
    r = run_fts("reproduce", "--write", cwd=tmp_path)
    assert r.code == 2 and one_line_error(r) and "run from the repository root" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_check_reads_the_working_directorys_file(tmp_path, quick_table):
    doc = tmp_path / "docs" / "reproduction.md"
    doc.parent.mkdir()
    doc.write_text(quick_table, encoding="utf-8")
    assert run_fts("reproduce", "--check", cwd=tmp_path).code == 0
    doc.write_text(quick_table + "edited\n", encoding="utf-8")
    r = run_fts("reproduce", "--check", cwd=tmp_path)
    assert r.code == 1 and "is stale" in r.stderr and "docs/reproduction.md" in r.stderr


def test_write_rewrites_the_working_directorys_file(tmp_path, quick_table):
    doc = tmp_path / "docs" / "reproduction.md"
    doc.parent.mkdir()
    doc.write_text("old\n", encoding="utf-8")
    assert run_fts("reproduce", "--write", cwd=tmp_path).code == 0
    assert doc.read_text(encoding="utf-8") == quick_table


def test_path_names_the_file_and_a_missing_one_is_named(tmp_path, quick_table):
    other = tmp_path / "table.md"
    other.write_text(quick_table, encoding="utf-8")
    assert run_fts("reproduce", "--check", "--path", str(other), cwd=tmp_path).code == 0
    r = run_fts("reproduce", "--check", "--path", str(tmp_path / "nope.md"), cwd=tmp_path)
    assert r.code == 2 and one_line_error(r) and "--path" in r.stderr and "nope.md" in r.stderr


def test_the_checkout_default_is_not_used_from_elsewhere(tmp_path):
    assert rep.find_doc(None, Path(rep.DOC).parents[1]) == rep.DOC
    with pytest.raises(rep.InputError, match="run from the repository root"):
        rep.find_doc(None, tmp_path)
