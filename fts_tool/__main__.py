"""``python -m fts_tool``: the command line (see :mod:`fts_tool._entry`)."""

from ._entry import main

main()
