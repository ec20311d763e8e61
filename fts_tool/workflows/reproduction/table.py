"""The reproduction table's rows, their kinds and the markdown rendering.

Every row says what kind of agreement it is (:data:`KINDS`); a row without a kind, with an
unknown one, or without the reason a non-reproduction needs, cannot be built, and
:func:`render` refuses anything that is not such a row.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["KINDS", "Row", "Section", "render", "pct", "g", "sci"]

KINDS = {
    "reproduced": "the paper's inputs go through fts and give the paper's number; nothing was "
                  "tuned to it",
    "calibrated": "fts parameters were fitted to this number (the row says which, to what): "
                  "the agreement holds by construction and tests nothing",
    "round trip": "the paper's values are the truth of a simulation that fts recovers: it "
                  "tests fts, not the paper",
    "does not reproduce": "from the paper's inputs fts gives another number; the row gives the "
                          "computed reason, or says that none was found",
}


@dataclass(frozen=True)
class Row:
    """One row: the quantity, the paper's number, fts's, the kind of agreement, why, and the
    test that checks it. ``why`` is required for every kind but ``reproduced``."""

    quantity: str
    paper: str
    fts: str
    kind: str
    why: str = ""
    test: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"row {self.quantity!r}: expected a kind in {sorted(KINDS)}, "
                             f"found {self.kind!r}")
        if self.kind != "reproduced" and not self.why.strip():
            raise ValueError(f"row {self.quantity!r}: a {self.kind!r} row must say why (what "
                             "was fitted or simulated, or the computed reason)")
        for name in ("quantity", "paper", "fts"):
            if not getattr(self, name).strip():
                raise ValueError(f"row {self.quantity!r}: empty {name}")
        for name in ("quantity", "paper", "fts", "kind", "why", "test"):
            if "|" in getattr(self, name) or "\n" in getattr(self, name):
                raise ValueError(f"row {self.quantity!r}: a '|' or a line break in {name} "
                                 "would break the table")


@dataclass
class Section:
    """A titled table with optional markdown before and after it."""

    title: str
    rows: list[Row]
    before: str = ""
    after: str = ""
    level: int = 2


def g(x: float, digits: int = 4) -> str:
    """``x`` to ``digits`` significant digits (a real minus sign, exponents as e8, e−5).

    Parameters
    ----------
    x : float
        The number.
    digits : int, optional
        Significant digits (default 4), as in the ``g`` format (trailing zeros dropped).

    Returns
    -------
    str
        E.g. ``g(2949.3) == "2949"``, ``g(-1.5e-5) == "−1.5e−5"``: every ``-`` is U+2212 and the
        exponent has no padding or plus sign.
    """
    text = f"{x:.{digits}g}"
    if "e" in text:
        mant, exp = text.split("e")
        text = f"{mant}e{int(exp)}"
    return text.replace("-", "−")


def sci(x: float, digits: int = 4) -> str:
    """``x`` in scientific notation with ``digits`` significant digits (1.488e−4).

    Parameters
    ----------
    x : float
        The number.
    digits : int, optional
        Significant digits of the mantissa (default 4), trailing zeros kept.

    Returns
    -------
    str
        E.g. ``sci(4.08e8) == "4.080e8"``; every ``-`` is U+2212, the exponent unpadded.
    """
    mant, exp = f"{x:.{digits - 1}e}".split("e")
    return f"{mant}e{int(exp)}".replace("-", "−")


def pct(a: float, b: float, digits: int = 1) -> str:
    """a relative to b as a signed percentage.

    Parameters
    ----------
    a : float
        The value compared.
    b : float
        The reference (non-zero).
    digits : int, optional
        Decimals of the percentage (default 1).

    Returns
    -------
    str
        100 (a / b - 1) with its sign and a "%" sign, e.g. ``"+1.2 %"`` or ``"−0.4 %"`` (U+2212).
    """
    return f"{100 * (a / b - 1):+.{digits}f} %".replace("-", "−")


HOW_TO_READ = """## How to read this table

Each row says what kind of agreement it is:

{kinds}

**Of the {n} rows, {counts}.**

The mechanism rows rest on a calibration, described at the top of their section: read them
with it. "paper" is the paper's number as printed (or the formula it states); "fts" is computed
by fts from the papers' inputs when this file is generated; "test" names the test that checks
the row (its expected value comes from the paper, a closed form or an independent computation,
never from this table).
"""


def _counts(sections: list[Section]) -> tuple[int, str]:
    rows = [r for s in sections for r in s.rows]
    parts: list[str] = []
    for kind in KINDS:
        n = sum(r.kind == kind for r in rows)
        parts.append(f"{n} {'are ' if not parts else ''}{kind}")
    text = ", ".join(parts[:-1]) + " and " + parts[-1]
    return len(rows), text.replace("round trip", "round trips").replace(
        "does not reproduce", "do not reproduce")


def _kind(k: str) -> str:
    return f"**{k}**" if k == "does not reproduce" else k


def render(header: str, sections: list[Section], footer: str) -> str:
    """The markdown document: ``header``, how to read it, every section, ``footer``.

    Parameters
    ----------
    header : str
        Markdown put first, as it is.
    sections : list of Section
        The sections in order; each becomes a heading of ``level`` ``#`` signs, its ``before``
        text, a six-column table (quantity, paper, fts, kind, why, test; a "does not reproduce"
        kind in bold) when it has rows, and its ``after`` text.
    footer : str
        Markdown appended at the end, as it is.

    Returns
    -------
    str
        The document, with the how-to-read section (the kinds of :data:`KINDS` and the count of
        rows of each) after the header.

    Raises
    ------
    TypeError
        A section's ``rows`` holds something that is not a :class:`Row`.
    """
    for s in sections:
        for r in s.rows:
            if not isinstance(r, Row):
                raise TypeError(f"section {s.title!r}: expected Row objects, found {r!r}")
    n, counts = _counts(sections)
    kinds = "\n".join(f"- **{k}**: {v}." for k, v in KINDS.items())
    out = [header, HOW_TO_READ.format(kinds=kinds, n=n, counts=counts)]
    for s in sections:
        out += ["#" * s.level + " " + s.title, ""]
        if s.before:
            out += [s.before.rstrip(), ""]
        if s.rows:
            out += ["| quantity | paper | fts | kind | why | test |", "|---|---|---|---|---|---|"]
            out += [f"| {r.quantity} | {r.paper} | {r.fts} | {_kind(r.kind)} | {r.why} | "
                    f"{r.test} |" for r in s.rows]
            out.append("")
        if s.after:
            out += [s.after.rstrip(), ""]
    return "\n".join(out).rstrip() + "\n" + footer
