"""docs/reproduction.md is generated from the code (issue #8): it must be current."""

from fts_tool.reproduce import main


def test_reproduction_table_is_current():
    assert main(["--check"]) == 0, "run: python -m fts_tool.reproduce --write"
