"""Python warnings raised inside a computation, kept with its result.

numpy, scipy, cvxpy and python-control speak through :mod:`warnings`. The public functions
(:func:`fts_tool.identify`, :func:`fts_tool.tune_pid`, :func:`fts_tool.tune_iff`,
:func:`fts_tool.check`) record the ones that say something into their artefact's ``warnings``
(a plant's ``fit.warnings``), so the file holds what the summary shows. Numerical noise
(overflow or an invalid value inside a routine whose result fts checks anyway) and
deprecation chatter are dropped.
"""

from __future__ import annotations

import dataclasses
import functools
import re
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["warning_texts", "records_warnings"]

F = TypeVar("F", bound=Callable[..., Any])

# RuntimeWarnings numpy/scipy raise inside a numerical routine whose result fts checks anyway
# (a non-finite sample, an overflowing trial point of the optimiser, a log of zero gain)
_NOISE = re.compile(r"overflow|underflow|invalid value|divide by zero|Mean of empty slice|"
                    r"Degrees of freedom <= 0|encountered in")
_QUIET_CATEGORIES = (DeprecationWarning, PendingDeprecationWarning, FutureWarning,
                     ImportWarning, ResourceWarning)


def warning_texts(caught: list[warnings.WarningMessage]) -> list[str]:
    """The captured warnings worth telling the user, one text each, in order, no repeats.

    Dropped: deprecation, pending-deprecation, future, import and resource warnings, and
    runtime warnings of numerical noise (overflow, underflow, invalid value, divide by zero,
    "Mean of empty slice", "Degrees of freedom <= 0", "... encountered in ...").

    Parameters
    ----------
    caught : list of warnings.WarningMessage
        The warnings recorded by ``warnings.catch_warnings(record=True)``, in the order raised.

    Returns
    -------
    list of str
        One text per distinct kept warning, its message with whitespace runs collapsed to one
        blank, followed by its category in parentheses, e.g. ``"... (UserWarning)"``.
    """
    out: list[str] = []
    for w in caught:
        if issubclass(w.category, _QUIET_CATEGORIES):
            continue
        text = " ".join(str(w.message).split())
        if issubclass(w.category, RuntimeWarning) and _NOISE.search(text):
            continue
        text = f"{text} ({w.category.__name__})"
        if text not in out:
            out.append(text)
    return out


def _attach(result: Any, texts: list[str]) -> Any:
    """``result`` with ``texts`` appended to its artefact's warnings (new objects)."""
    art = getattr(result, "artefact", None)
    if not texts or art is None:
        return result
    def added(model: Any) -> Any:
        have = list(model.warnings)
        return model.model_copy(update={"warnings": have + [t for t in texts if t not in have]})

    fit = getattr(art, "fit", None)
    if fit is not None and hasattr(fit, "warnings"):  # a plant: its fit holds the warnings
        new = art.model_copy(update={"fit": added(fit)})
    elif hasattr(art, "warnings"):
        new = added(art)
    else:
        return result
    return dataclasses.replace(result, artefact=new)


def records_warnings(fn: F) -> F:
    """Run ``fn`` recording Python warnings; append those worth saying to the artefact of the
    result it returns (see the module docstring).

    A decorator. Inside the wrapper every warning is recorded (filter ``"default"``), so none
    reaches the caller's filters or is shown. The texts of :func:`warning_texts` not yet in
    the list are appended to ``result.artefact.fit.warnings`` (a plant) or else to
    ``result.artefact.warnings``, through ``model_copy`` and ``dataclasses.replace`` (new objects;
    the result must be a dataclass with an ``artefact`` field). A result without an
    ``artefact`` or with no such list is returned unchanged.

    Parameters
    ----------
    fn : callable
        The function to wrap, returning a dataclass with a pydantic ``artefact`` field.

    Returns
    -------
    callable
        The wrapper, with ``fn``'s name, docstring and signature (``functools.wraps``).
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            result = fn(*args, **kwargs)
        return _attach(result, warning_texts(caught))

    return wrapper  # type: ignore[return-value]
