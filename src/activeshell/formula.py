"""Safe arithmetic formulas from configuration files, e.g. ``0.442*5*exp(-5*(t-2))``.

The text is parsed with :mod:`ast` and only numbers, the allowed variables, + - * / ** and a
fixed set of functions are accepted; anything else is rejected with the offending token named.
Nothing is passed to ``eval``.
"""

from __future__ import annotations

import ast
import operator
from collections.abc import Callable, Sequence
from functools import cached_property

import numpy as np

from activeshell.errors import ParameterError

FUNCTIONS: dict[str, Callable] = {
    "exp": np.exp, "log": np.log, "sqrt": np.sqrt, "sin": np.sin, "cos": np.cos,
    "tan": np.tan, "tanh": np.tanh, "sinh": np.sinh, "cosh": np.cosh, "abs": np.abs,
    "arctan": np.arctan, "minimum": np.minimum, "maximum": np.maximum,
}
CONSTANTS = {"pi": np.pi, "e": np.e}
_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}


def checked_setting(text: str, variables: Sequence[str]) -> str:
    """``text`` if it parses as a formula of ``variables``; else the parse error as the
    ValueError a settings validator raises (so the message names the key)."""
    try:
        Formula(text, variables)
    except ParameterError as exc:
        raise ValueError(str(exc)) from None
    return text


def at_points(setting: float | str, points: np.ndarray) -> np.ndarray:
    """A number, or a formula of ``x, y, z``, at ``points (n, 3)``: a new float array ``(n,)``
    (a settings value such as an initial thickness or concentration; its caller checks it)."""
    n = points.shape[0]
    if isinstance(setting, str):
        x, y, z = points.T
        values = Formula(setting, ("x", "y", "z"))(x=x, y=y, z=z)
        return np.array(np.broadcast_to(np.asarray(values, dtype=float), (n,)))
    return np.full(n, float(setting))


class Formula:
    """A parsed formula; call it with the variables as keyword arguments (arrays broadcast)."""

    def __init__(self, text: str, variables: Sequence[str] = ("t",)) -> None:
        if not isinstance(text, str) or not text.strip():
            raise ParameterError(f"formula must be a non-empty string, got {text!r}")
        self.text = text
        self.variables = tuple(variables)
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            raise ParameterError(f"formula {text!r} does not parse: {exc.msg} at column "
                                 f"{exc.offset}") from None
        self._check(tree.body)
        self._tree = tree.body

    def _bad(self, node: ast.AST, what: str) -> ParameterError:
        token = ast.get_source_segment(self.text.strip(), node) or type(node).__name__
        allowed = ", ".join(self.variables) or "none"
        return ParameterError(f"formula {self.text!r}: {what} {token!r} is not allowed "
                              f"(variables: {allowed}; functions: {', '.join(FUNCTIONS)}; "
                              f"constants: pi, e)")

    def _check(self, node: ast.AST) -> None:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise self._bad(node, "constant")
        elif isinstance(node, ast.Name):
            if node.id not in self.variables and node.id not in CONSTANTS:
                raise self._bad(node, "name")
        elif isinstance(node, ast.BinOp):
            if type(node.op) not in _BINARY:
                raise self._bad(node, "operator in")
            self._check(node.left)
            self._check(node.right)
        elif isinstance(node, ast.UnaryOp):
            if type(node.op) not in _UNARY:
                raise self._bad(node, "operator in")
            self._check(node.operand)
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                raise self._bad(node.func, "function")
            if node.keywords:
                raise self._bad(node, "keyword argument in")
            for arg in node.args:
                self._check(arg)
        else:
            raise self._bad(node, "expression")

    def _eval(self, node: ast.AST, env: dict):
        if isinstance(node, ast.Constant):
            return float(node.value)
        if isinstance(node, ast.Name):
            return env[node.id] if node.id in env else CONSTANTS[node.id]
        if isinstance(node, ast.BinOp):
            return _BINARY[type(node.op)](self._eval(node.left, env), self._eval(node.right, env))
        if isinstance(node, ast.UnaryOp):
            return _UNARY[type(node.op)](self._eval(node.operand, env))
        return FUNCTIONS[node.func.id](*(self._eval(a, env) for a in node.args))

    @cached_property
    def names(self) -> frozenset[str]:
        """The variables the formula uses (a subset of ``variables``; found once)."""
        return frozenset(node.id for node in ast.walk(self._tree)
                         if isinstance(node, ast.Name) and node.id in self.variables)

    def __call__(self, **values) -> np.ndarray | float:
        missing = set(self.variables) - set(values)
        if missing:
            raise ParameterError(f"formula {self.text!r} needs values for {sorted(missing)}")
        with np.errstate(all="ignore"):
            out = self._eval(self._tree, values)
        return out

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Formula) and other.text == self.text
                and other.variables == self.variables)

    def __hash__(self) -> int:
        return hash((self.text, self.variables))

    def __repr__(self) -> str:
        return f"Formula({self.text!r})"
