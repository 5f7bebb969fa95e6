"""Safe arithmetic formulas from configuration files, e.g. ``0.442*5*exp(-5*(t-2))``.

The text is parsed with :mod:`ast` and only numbers, the allowed variables, + - * / ** and a
fixed set of functions are accepted; anything else is rejected with the offending token named.
Nothing is passed to ``eval``. A formula is at most :data:`MAX_LENGTH` characters long and its
operations nest at most :data:`MAX_DEPTH` deep (the parser and the evaluator recurse once per
level), and the arithmetic is numpy's: a value too large for a float is refused by name where
the formula has no variable in it, and is infinite (for the caller's finiteness checks)
otherwise.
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
#: the longest formula accepted, in characters (a fitted polynomial of a hundred terms fits)
MAX_LENGTH = 2000
#: the deepest nesting of operations accepted: a sum of n terms nests n - 1 deep
MAX_DEPTH = 200
#: the length of a formula's text quoted in a message
QUOTED = 60


def quoted(text: str, limit: int = QUOTED) -> str:
    """``repr(text)``, cut to about ``limit`` characters with its length said when longer (a
    message never echoes a 100 kB value whole)."""
    if len(text) <= limit:
        return repr(text)
    return f"{text[:limit]!r}... ({len(text)} characters)"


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
        if len(text) > MAX_LENGTH:
            raise ParameterError(f"formula {quoted(text)} is longer than {MAX_LENGTH} "
                                 "characters")
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            raise ParameterError(f"formula {quoted(text)} does not parse: {exc.msg} at column "
                                 f"{exc.offset}") from None
        except (RecursionError, MemoryError):   # the parser's own stack, before our bound
            raise self._too_deep() from None
        if _depth(tree.body) > MAX_DEPTH:
            raise self._too_deep()
        self._check(tree.body)
        self._tree = tree.body
        self._check_constants(tree.body)

    def _too_deep(self) -> ParameterError:
        return ParameterError(f"formula {quoted(self.text)} has its operations nested deeper "
                              f"than {MAX_DEPTH} (a sum of more than {MAX_DEPTH} terms?); "
                              "write it shorter")

    def _bad(self, node: ast.AST, what: str) -> ParameterError:
        token = ast.get_source_segment(self.text.strip(), node) or type(node).__name__
        allowed = ", ".join(self.variables) or "none"
        return ParameterError(f"formula {quoted(self.text)}: {what} {quoted(token)} is not "
                              f"allowed (variables: {allowed}; functions: "
                              f"{', '.join(FUNCTIONS)}; constants: pi, e)")

    def _check(self, node: ast.AST) -> None:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise self._bad(node, "constant")
            if isinstance(node.value, float) and not np.isfinite(node.value):   # 1e400
                raise ParameterError(f"formula {quoted(self.text)}: the number "
                                     f"{quoted(ast.get_source_segment(self.text.strip(), node))}"
                                     " is beyond the largest float (about 1.8e308)")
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

    def _check_constants(self, tree: ast.AST) -> None:
        """Evaluate each largest part of the formula that holds no variable, once: a part
        whose value is beyond the largest float (``10**400``, ``9**9**9**9``) is refused here,
        with the formula and the part named, instead of turning into inf when it runs."""
        stack = [tree]
        while stack:
            node = stack.pop()
            if self._is_constant(node):
                with np.errstate(over="raise", divide="ignore", invalid="ignore"):
                    try:
                        self._eval(node, {})
                    except (FloatingPointError, OverflowError):
                        part = ast.get_source_segment(self.text.strip(), node) or "a part"
                        raise ParameterError(
                            f"formula {quoted(self.text)} overflows: {quoted(part)} is beyond "
                            "the largest float (about 1.8e308)") from None
                continue
            stack.extend(node.args if isinstance(node, ast.Call) else
                         (c for c in ast.iter_child_nodes(node) if isinstance(c, ast.expr)))

    def _is_constant(self, node: ast.AST) -> bool:
        """Whether ``node`` holds no variable (only numbers, pi, e and functions of them)."""
        return not any(isinstance(n, ast.Name) and n.id in self.variables
                       for n in ast.walk(node))

    def _eval(self, node: ast.AST, env: dict):
        if isinstance(node, ast.Constant):
            return np.float64(node.value)   # numpy's arithmetic: 10.0**400 is inf, not an error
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
            raise ParameterError(f"formula {quoted(self.text)} needs values for "
                                 f"{sorted(missing)}")
        # scalars as numpy floats too, so that every operation follows numpy's rules: a value
        # beyond the largest float is inf (its caller's finiteness check names the formula
        # and where), as in an array, not an OverflowError from Python's float power
        env = {k: np.float64(v) if isinstance(v, (int, float)) else v
               for k, v in values.items()}
        with np.errstate(all="ignore"):
            return self._eval(self._tree, env)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Formula) and other.text == self.text
                and other.variables == self.variables)

    def __hash__(self) -> int:
        return hash((self.text, self.variables))

    def __repr__(self) -> str:
        return f"Formula({quoted(self.text)})"


def _depth(tree: ast.AST) -> int:
    """How deep the operations of ``tree`` nest, counted without recursion (the tree may be
    deeper than Python's stack)."""
    deepest, stack = 0, [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node)
                     if not isinstance(child, (ast.operator, ast.unaryop, ast.expr_context)))
    return deepest
