"""Safe arithmetic expressions of named parameters (node coordinates, element sizes).

Only numbers, parameter names, + - * / **, unary minus and sqrt/sin/cos/tan/abs/pi are
allowed; evaluation with numpy arrays broadcasts, which is what batched evaluation uses.
"""

from __future__ import annotations

import ast
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["compile_expr", "Expr"]

MAX_EXPONENT = 16
MAX_EXPRESSION_CHARS = 1000
_FUNCS = {"sqrt": np.sqrt, "sin": np.sin, "cos": np.cos, "tan": np.tan, "abs": np.abs}
_CONSTS = {"pi": np.pi}


class Expr:
    """A compiled expression; ``names`` are the parameters it uses."""

    def __init__(self, text: str | float, where: str):
        self.text = str(text)
        self.where = where
        if len(self.text) > MAX_EXPRESSION_CHARS:
            raise InputError(f"expected an expression of at most {MAX_EXPRESSION_CHARS} "
                             f"characters, found {len(self.text)}", where=where)
        try:
            tree = ast.parse(self.text, mode="eval")
        except SyntaxError as err:
            raise InputError(f"invalid expression {self.text!r} ({err.msg})", where=where) \
                from None
        self.names: set[str] = set()
        self._check(tree.body)
        self._code = compile(tree, "<expr>", "eval")

    def _check(self, node: ast.AST) -> None:
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            return
        if isinstance(node, ast.Name):
            if node.id not in _FUNCS:
                if node.id not in _CONSTS:
                    self.names.add(node.id)
            return
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            # an exponent must be a small literal: 9**9**9 would never finish
            exp = node.right.operand if isinstance(node.right, ast.UnaryOp) else node.right
            if not (isinstance(exp, ast.Constant) and isinstance(exp.value, int | float)
                    and abs(exp.value) <= MAX_EXPONENT):
                raise InputError(f"expression {self.text!r}: an exponent must be a number "
                                 f"of magnitude at most {MAX_EXPONENT}", where=self.where)
            self._check(node.left)
            return
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub | ast.Mult |
                                                      ast.Div):
            self._check(node.left)
            self._check(node.right)
            return
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            self._check(node.operand)
            return
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id in _FUNCS and not node.keywords:
            for a in node.args:
                self._check(a)
            return
        raise InputError(f"unsupported syntax in expression {self.text!r}; allowed: numbers, "
                         "parameter names, + - * / **, sqrt, sin, cos, tan, abs, pi",
                         where=self.where)

    def __call__(self, params: Mapping[str, Any]) -> Any:
        """Evaluate with the parameter values ``params`` (arrays broadcast)."""
        missing = self.names - set(params)
        if missing:
            raise InputError(f"expression {self.text!r} uses unknown parameter(s) "
                             f"{sorted(missing)}; known: {', '.join(sorted(params))}",
                             where=self.where)
        return eval(self._code, {"__builtins__": {}}, {**_FUNCS, **_CONSTS, **params})  # noqa: S307


def compile_expr(text: str | float, where: str) -> Expr:
    """Compile ``text`` (a number or an expression); errors name ``where``.

    Parameters
    ----------
    text : str or float
        A number, or an expression of parameter names with numbers, ``+ - * / **`` (a literal
        exponent of magnitude at most 16), unary minus and ``sqrt``, ``sin``, ``cos``, ``tan``,
        ``abs``, ``pi``; at most 1000 characters.
    where : str
        Where the expression came from (e.g. ``"file.toml: nodes.4"``), put in error messages.

    Returns
    -------
    Expr
        The compiled expression; ``Expr.names`` holds the parameter names it uses, and calling
        it with a mapping of parameter values evaluates it (numpy arrays broadcast).

    Raises
    ------
    InputError
        From :class:`Expr`: the text is too long, not valid Python syntax, uses a construct
        outside the allowed set, or has a non-literal or too large exponent.
    """
    return Expr(text, where)
