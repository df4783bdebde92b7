"""Arithmetic expressions (constraint strings of a scenario file) turned into sympy without eval.

sympy's `parse_expr` and `sympify` run the string as Python, so a scenario file could run
any code.  Here the string is only parsed by Python's `ast` (mode="eval"), which executes
nothing, and the sympy expression is built node by node from a whitelist:

- names: the symbols the caller gives, the constants `pi` and `E`;
- numbers: int and float literals (no complex, no bool, no strings);
- the operators + - * / ** and unary + -, parentheses;
- calls, with positional arguments only, of the functions in `FUNCTIONS`.

Anything else (attribute access, subscripts, lambda, comprehensions, conditional
expressions, keyword arguments, walrus, f-strings ...) is an `ExpressionError` naming the
construct.  Input is bounded in length and nesting depth, and a power whose result would
be a huge exact number (`9**9**9**9`) is refused before sympy tries to compute it, and
so is a function call or power whose value is a constant that is not real (`acos(-10)`)
or beyond double range (`10**400`).

The result equals what `parse_expr` gave, except that a float literal is read as Python
reads it (the nearest double), where `parse_expr` kept every decimal digit written: they
differ beyond the 15th significant digit, which the float64 evaluation drops anyway.
"""

from __future__ import annotations

import ast
import cmath
from collections.abc import Callable, Mapping

import sympy as sp

MAX_LENGTH = 2000  # characters; shipped constraints are under 20
MAX_DEPTH = 100  # AST nesting; keeps the recursive builder far from Python's recursion limit
# |exponent| x (digits of the exact numbers in the base): 10**1000 passes, (10**1000)**1000
# does not, so sympy never evaluates an integer with millions of digits.
MAX_POWER_SIZE = 10_000

# name -> (sympy function, numbers of positional arguments it takes)
FUNCTIONS: dict[str, tuple[Callable[..., sp.Expr], tuple[int, ...]]] = {
    "sin": (sp.sin, (1,)),
    "cos": (sp.cos, (1,)),
    "tan": (sp.tan, (1,)),
    "asin": (sp.asin, (1,)),
    "acos": (sp.acos, (1,)),
    "atan": (sp.atan, (1,)),
    "atan2": (sp.atan2, (2,)),
    "sinh": (sp.sinh, (1,)),
    "cosh": (sp.cosh, (1,)),
    "tanh": (sp.tanh, (1,)),
    "exp": (sp.exp, (1,)),
    "log": (sp.log, (1, 2)),  # log(x) or log(x, base), as sympy
    "sqrt": (sp.sqrt, (1,)),
    "Abs": (sp.Abs, (1,)),
    "abs": (sp.Abs, (1,)),
}
CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi, "E": sp.E}

_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
}
_UNARY = {ast.UAdd: lambda a: +a, ast.USub: lambda a: -a}
_OPERATOR_TEXT = {
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.MatMult: "@",
    ast.LShift: "<<",
    ast.RShift: ">>",
    ast.BitOr: "|",
    ast.BitXor: "^",
    ast.BitAnd: "&",
    ast.Invert: "~",
    ast.Not: "not",
}
# What a refused node is called in the error message; any other node is named by its class.
_CONSTRUCTS = {
    ast.Attribute: "attribute access",
    ast.Subscript: "subscript",
    ast.Lambda: "lambda",
    ast.ListComp: "comprehension",
    ast.SetComp: "comprehension",
    ast.DictComp: "comprehension",
    ast.GeneratorExp: "comprehension",
    ast.IfExp: "conditional expression",
    ast.NamedExpr: "assignment expression (:=)",
    ast.JoinedStr: "f-string",
    ast.FormattedValue: "f-string",
    ast.Compare: "comparison",
    ast.BoolOp: "boolean operator",
    ast.Tuple: "tuple",
    ast.List: "list",
    ast.Set: "set",
    ast.Dict: "dict",
    ast.Starred: "starred argument",
    ast.Await: "await",
    ast.Yield: "yield",
    ast.YieldFrom: "yield",
    ast.Slice: "slice",
}


class ExpressionError(ValueError):
    """An expression that is refused; the message names the construct and quotes it."""


def parse_expression(text: str, symbols: Mapping[str, sp.Symbol]) -> sp.Expr:
    """The sympy expression of `text` over `symbols`, built from its AST without evaluating Python.

    Raises ExpressionError for anything outside the whitelist of the module docstring; unknown
    names are all listed in one message, "unknown symbol(s) a, b in '...' (allowed: ...)".
    """
    if not isinstance(text, str):
        raise ExpressionError(f"the expression must be a string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression too long: {len(text)} characters, at most {MAX_LENGTH}")
    if not text.strip():
        raise ExpressionError("cannot parse '': the expression is empty")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError) as exc:  # ValueError: null bytes
        raise ExpressionError(f"cannot parse '{text}': {exc}") from exc
    depth = _depth(tree)
    if depth > MAX_DEPTH:
        raise ExpressionError(f"expression nested too deeply: depth {depth}, at most {MAX_DEPTH}")
    builder = _Builder(text.strip(), symbols)
    try:
        expr = builder.build(tree.body)
    except (TypeError, ArithmeticError) as exc:  # sympy refusing a well-formed call; not seen so far
        raise ExpressionError(f"cannot build '{text}': {exc}") from exc
    if builder.unknown:
        raise ExpressionError(
            f"unknown symbol(s) {', '.join(sorted(builder.unknown))} in '{text}' "
            f"(allowed: {' '.join(symbols)} {' '.join(CONSTANTS)})"
        )
    if expr.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise ExpressionError(f"'{text}' is not finite (it is {expr})")
    return expr


def _depth(tree: ast.AST) -> int:
    """Nesting depth of the tree, without recursion (a 2,000-deep '-----x' must not overflow)."""
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return deepest


class _Builder:
    def __init__(self, text: str, symbols: Mapping[str, sp.Symbol]) -> None:
        self.text = text
        self.symbols = symbols
        self.unknown: set[str] = set()

    def quote(self, node: ast.AST) -> str:
        segment = ast.get_source_segment(self.text, node) or ast.dump(node)
        return segment if len(segment) <= 80 else segment[:77] + "..."

    def refuse(self, what: str, node: ast.AST) -> ExpressionError:
        return ExpressionError(f"{what} is not allowed ('{self.quote(node)}')")

    def build(self, node: ast.AST) -> sp.Expr:
        if isinstance(node, ast.Constant):
            return self.number(node)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.UnaryOp):
            if type(node.op) not in _UNARY:
                raise self.refuse(
                    f"operator '{_OPERATOR_TEXT.get(type(node.op), type(node.op).__name__)}'", node
                )
            return _UNARY[type(node.op)](self.build(node.operand))
        if isinstance(node, ast.BinOp):
            return self.binary(node)
        if isinstance(node, ast.Call):
            return self.call(node)
        raise self.refuse(_CONSTRUCTS.get(type(node), type(node).__name__), node)

    def number(self, node: ast.Constant) -> sp.Expr:
        value = node.value
        # bool is an int subclass: True must not pass as 1
        if isinstance(value, bool) or not isinstance(value, int | float):
            kind = {str: "string literal", bytes: "bytes literal", complex: "complex number"}.get(
                type(value), f"constant {value!r}"
            )
            raise self.refuse(kind, node)
        if isinstance(value, int):
            return sp.Integer(value)
        if value != value or value in (float("inf"), float("-inf")):  # 1e999 reads as inf
            raise self.refuse("a number that is not finite", node)
        return sp.Float(value)

    def name(self, node: ast.Name) -> sp.Expr:
        if node.id in self.symbols:
            return self.symbols[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        if node.id in FUNCTIONS:
            raise ExpressionError(f"function '{node.id}' must be called, as in {node.id}(x)")
        # collected, not raised, so every unknown name is listed at once
        self.unknown.add(node.id)
        return sp.Dummy(node.id)

    def binary(self, node: ast.BinOp) -> sp.Expr:
        if isinstance(node.op, ast.Pow):
            base, exponent = self.build(node.left), self.build(node.right)
            if exponent.is_Number:
                digits = sum(len(str(abs(n.p))) + len(str(n.q)) for n in base.atoms(sp.Rational))
                if abs(float(exponent)) * max(1, digits) > MAX_POWER_SIZE:
                    raise self.refuse("a power this large", node)
            return self.real_constant(base**exponent, node)
        if type(node.op) not in _BINARY:
            raise self.refuse(f"operator '{_OPERATOR_TEXT.get(type(node.op), type(node.op).__name__)}'", node)
        left, right = self.build(node.left), self.build(node.right)
        # sympy gives zoo for 1/0 but raises ZeroDivisionError for 1.5/0.0: one message for both
        if isinstance(node.op, ast.Div) and right.is_zero:
            raise ExpressionError(f"division by zero in '{self.quote(node)}'")
        return _BINARY[type(node.op)](left, right)

    def call(self, node: ast.Call) -> sp.Expr:
        if not isinstance(node.func, ast.Name):
            self.build(node.func)  # refuses attribute access, lambda ... by their own name
            raise self.refuse("calling anything but a named function", node)
        name = node.func.id
        if name not in FUNCTIONS:
            raise ExpressionError(
                f"function '{name}' is not allowed ('{self.quote(node)}'; allowed: {' '.join(FUNCTIONS)})"
            )
        if node.keywords:
            raise self.refuse("keyword argument", node)
        function, arities = FUNCTIONS[name]
        if len(node.args) not in arities:
            counts = " or ".join(map(str, arities))
            raise ExpressionError(f"function '{name}' takes {counts} argument(s), got {len(node.args)}")
        return self.real_constant(function(*(self.build(arg) for arg in node.args)), node)

    def real_constant(self, expr: sp.Expr, node: ast.AST) -> sp.Expr:
        """expr, if it has a symbol or is a real number within double range; refused otherwise.

        A constraint is real and is evaluated in float64.  And sympy can take minutes to
        evaluate a function of a complex constant (Abs(1/log(acos(-10)))), so none reaches
        the next call.
        """
        if expr.free_symbols:
            return expr
        try:
            value = complex(expr.evalf(15))
        except (TypeError, ValueError, ArithmeticError):
            value = complex("nan")
        if not (cmath.isfinite(value) and value.imag == 0):
            shown = str(expr if not expr.is_number else expr.evalf(5))
            raise ExpressionError(
                f"'{self.quote(node)}' is not a real number a double can hold (it is {shown[:40]})"
            )
        return expr
