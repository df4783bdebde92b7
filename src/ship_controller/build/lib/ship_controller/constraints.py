"""Constraints as expressions, turned into A nu_dot = b in body accelerations (MATH.md).

Variables: x y z phi theta psi (eta, NED and ZYX Euler), u v w p q r (nu, body), t (s).
- An expression without u..r is holonomic, h(eta, t) = 0, stabilised by
  h_ddot + beta h_dot + alpha h = 0 (paper eq. 22):
      A = dh/deta J(eta),  h_dot = A nu + dh/dt,
      b = -(dh_dot/deta J(eta) nu + dh_dot/dt) - beta h_dot - alpha h.
- An expression with u..r is velocity-level, g(eta, nu, t) = 0, stabilised by
  g_dot + beta g = 0:  A = dg/dnu,  b = -(dg/deta J(eta) nu + dg/dt) - beta g.
sympy derives all of this once and its printer writes it as the source of a compiled
per-ship kernel, `_evaluate(eta, nu, t, out)`, with `batch_evaluate` (N ships) and the fused
control step (control_law) beside it, in one generated module per constraint set (see
generate_source): nothing symbolic runs in the control loop.  The module is written into
ship_controller.jit.generated_dir(), named by a hash of the set's structure (its numbers,
alpha and beta included, are a runtime vector: AbstractSet) and of every kernel source, and
compiled with numba's on-disk cache: the first process with a new structure derives, writes
and compiles it (1-3 s); later ones, and sets that differ only in numbers, import it and
load the machine code (no sympy derivation either).  Beyond MAX_GENERATED_SETS sets the oldest are pruned.

CompiledConstraints.cached (what the controller node uses) goes one step further: it keys a
small index file (set_<hash>.json in generated_dir()) on the set's text (names, expressions,
alpha, beta, the path group's parameters) and every kernel source; a set seen before is
loaded from that index and its generated module without importing sympy at all (sympy's
import alone is 0.5 s, a fifth of a node's start).  sympy is imported only when something
is parsed, derived or generated.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import hashlib
import importlib.util
import json
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ship_plant.kinematics import Array

from .jit import KERNELS_DIGEST, generated_dir

if TYPE_CHECKING:
    import sympy as sp

_SYMBOL_NAMES = ("ETA", "NU", "T", "_SYMBOLS")


def _define_symbols() -> tuple:
    """(ETA, NU, T, _SYMBOLS) of this module, made at their first use (sympy imported then)."""
    g = globals()
    if "_SYMBOLS" in g:
        return g["ETA"], g["NU"], g["T"], g["_SYMBOLS"]
    import sympy as sp

    eta = sp.symbols("x y z phi theta psi", real=True)
    nu = sp.symbols("u v w p q r", real=True)
    t = sp.Symbol("t", real=True)
    g.update(ETA=eta, NU=nu, T=t, _SYMBOLS={str(s): s for s in (*eta, *nu, t)})
    return eta, nu, t, g["_SYMBOLS"]


def __getattr__(name: str):
    """ETA (x y z phi theta psi), NU (u v w p q r), T (t): sympy symbols, made when first asked for."""
    if name in _SYMBOL_NAMES:
        _define_symbols()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class ConstraintError(ValueError):
    """A constraint that cannot be used, naming the constraint."""


@dataclass(frozen=True)
class Constraint:
    name: str
    expression: str
    alpha: float = 1.0  # 1/s^2, holonomic only
    beta: float = 2.0  # 1/s
    # A constraint derived by the controller itself (ship_controller.path: heading, speed) comes
    # as a sympy expression in the symbols of this module; `expression` is then only its text.
    symbolic: sp.Expr | None = field(default=None, compare=False, repr=False)


def symbolic_jacobian() -> sp.Matrix:
    """J(eta) of paper eq. 6 in sympy."""
    import sympy as sp

    eta, _, _, _ = _define_symbols()
    phi, theta, psi = eta[3:]
    cf, sf, ct, st, cs, ss = sp.cos(phi), sp.sin(phi), sp.cos(theta), sp.sin(theta), sp.cos(psi), sp.sin(psi)
    R = sp.Matrix(
        [
            [cs * ct, -ss * cf + cs * st * sf, ss * sf + cs * cf * st],
            [ss * ct, cs * cf + sf * st * ss, -cs * sf + st * ss * cf],
            [-st, ct * sf, ct * cf],
        ]
    )
    Tm = sp.Matrix([[1, sf * sp.tan(theta), cf * sp.tan(theta)], [0, cf, -sf], [0, sf / ct, cf / ct]])
    return sp.diag(R, Tm)


def parse_constraint(constraint: Constraint) -> sp.Expr:
    """The sympy expression of a constraint; a clear error naming it if it is not valid."""
    # Parsed from the AST against a whitelist (expressions.py): a scenario file's string is
    # never run as Python.  Functions: expressions.FUNCTIONS; constants pi and E.
    from .expressions import ExpressionError, parse_expression

    symbols = _define_symbols()[3]
    if constraint.symbolic is not None:
        expr = constraint.symbolic
    else:
        try:
            expr = parse_expression(constraint.expression, symbols)
        except ExpressionError as exc:
            raise ConstraintError(f"constraint '{constraint.name}': {exc}") from exc
    if not (constraint.alpha >= 0 and constraint.beta >= 0):
        raise ConstraintError(f"constraint '{constraint.name}': alpha and beta must be >= 0")
    return expr


def is_velocity_level(expr: sp.Expr) -> bool:
    return bool(expr.free_symbols & set(_define_symbols()[1]))


def derive_rows(
    expr: sp.Expr, constraint: Constraint, J: sp.Matrix
) -> tuple[list[sp.Expr], sp.Expr, sp.Expr, sp.Expr]:
    """(A row, b, value, rate) of one constraint in sympy; rate is h_dot, or 0 for velocity-level."""
    import sympy as sp

    ETA, NU, T, _ = _define_symbols()  # noqa: N806 (the module's names)
    eta, nu = sp.Matrix(ETA), sp.Matrix(NU)
    eta_dot = J * nu
    if is_velocity_level(expr):
        A = [sp.diff(expr, s) for s in NU]
        drift = (sp.Matrix([expr]).jacobian(eta) * eta_dot)[0] + sp.diff(expr, T)
        return A, -drift - constraint.beta * expr, expr, sp.Integer(0)
    grad = sp.Matrix([expr]).jacobian(eta)
    A_row = grad * J
    h_dot = (A_row * nu)[0] + sp.diff(expr, T)
    drift = (sp.Matrix([h_dot]).jacobian(eta) * eta_dot)[0] + sp.diff(h_dot, T)
    b = -drift - constraint.beta * h_dot - constraint.alpha * expr
    return list(A_row), b, expr, h_dot


ROW_SIZE = 9  # one constraint's row of the kernels' output: A (6), b, value, rate
R_B, R_VALUE, R_RATE = 6, 7, 8


def _kernel_printer():
    """The _KernelPrinter class (defined at first use: it subclasses sympy's printer)."""
    global _KernelPrinter
    if _KernelPrinter is None:
        _KernelPrinter = _define_kernel_printer()
    return _KernelPrinter


_KernelPrinter = None


def _define_kernel_printer():
    from sympy.printing.precedence import precedence
    from sympy.printing.pycode import PythonCodePrinter

    class _KernelPrinter(PythonCodePrinter):
        """Python (math module) source that numba compiles.

        Floats are written with repr, exactly (sympy's printers, and so the old lambdify, wrote
        15 digits: 72.79921675033978 became 72.7992167503398; the set's own numbers are not in the
        code at all but in CompiledConstraints.constants, AbstractSet); integers beyond 2^53 as
        floats (numba's integers are 64-bit; numpy saw Python's arbitrary ones converted).
        """

        def _print_Float(self, expr):  # noqa: N802 (sympy's printer method names)
            return repr(float(expr))

        def _print_Pow(self, expr, rational=False):  # noqa: N802
            # A negative integer power of 0 raises ZeroDivisionError in numba; as a float power it is
            # inf, as numpy's (and x**-1 is printed 1/x: inf under error_model="numpy").
            if expr.exp.is_Integer and expr.exp < -1:
                base = self.parenthesize(expr.base, precedence(expr), strict=False)
                return f"{base}**({float(expr.exp)!r})"
            return super()._print_Pow(expr, rational=rational)

        def _print_Integer(self, expr):  # noqa: N802 (sympy's printer method names)
            return str(expr.p) if abs(expr.p) < 2**53 else repr(float(expr))

        def _print_Rational(self, expr):  # noqa: N802
            if abs(expr.p) < 2**53 and abs(expr.q) < 2**53:
                return f"({expr.p}/{expr.q})"
            return repr(float(expr))

    return _KernelPrinter


GENERATED_TEMPLATE = '''"""GENERATED by ship_controller.constraints from this constraint set: do not edit.

{description}
"""

import math

import numpy as np

from ship_controller.control_law import OUTPUT_SIZE, _control_finish, _control_prepare
from ship_controller.jit import kernel
from ship_plant.dynamics import WORK_SIZE

M = {m}


@kernel
def _evaluate(eta, nu, t, k, out):
    """out (M, 9): rows [A (6), b, value, rate] of each constraint at (eta, nu, t) of one ship.

    k (K,): the set's numbers (CompiledConstraints.constants)."""
    x, y, z, phi, theta, psi = eta[0], eta[1], eta[2], eta[3], eta[4], eta[5]
    u, v, w, p, q, r = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
{unpack}
{body}


@kernel
def batch_evaluate(eta, nu, t, k):
    """(N, 6), (N, 6), (N,), (1 or N, K) -> (N, M, 9)."""
    n = eta.shape[0]
    out = np.empty((n, M, 9))
    for i in range(n):
        _evaluate(eta[i], nu[i], t[i], k[i if k.shape[0] > 1 else 0], out[i])
    return out


@kernel
def batch_control_step(params, mass, compensator_mass, gain_rows, settings, flags, x, t, k, state):
    """The control step of N ships (ship_controller.control_law.ConstrainedMotionController.step_batch).

    -> (N, OUTPUT_SIZE) outputs, (N, M, 9) constraint rows; `state` (N, STATE_SIZE) updated.
    k (1 or N, K): the constraint set's numbers.
    """
    n = x.shape[0]
    out = np.empty((n, OUTPUT_SIZE))
    rows = np.empty((n, M, 9))
    eta = np.empty(6)
    Q = np.empty(6)
    work = np.empty(WORK_SIZE)
    for i in range(n):
        _control_prepare(params[i if params.shape[0] > 1 else 0], x[i], eta, Q, work)
        _evaluate(eta, x[i, 7:], t, k[i if k.shape[0] > 1 else 0], rows[i])
        _control_finish(
            mass[i if mass.shape[0] > 1 else 0],
            compensator_mass[i if compensator_mass.shape[0] > 1 else 0],
            gain_rows[i if gain_rows.shape[0] > 1 else 0],
            settings,
            flags,
            x[i, 7:],
            eta,
            Q,
            rows[i],
            state[i],
            out[i],
        )
    return out, rows
'''


CONSTANT_PREFIX = "k_"  # the symbols of a set's numbers in the generated code (k_0 = k[0], ...)


@dataclass(frozen=True)
class AbstractSet:
    """A constraint set with its numbers taken out: what the generated code depends on.

    Every Float of the expressions (each occurrence, in order) and every constraint's alpha and
    beta become symbols k_0, k_1, ...; `constants` holds their values.  Sets that differ
    only in numbers (a speed, gains, a curve's coefficients) share one compiled kernel, when
    sympy orders their terms alike: its canonical order compares numbers inside a power's base,
    so (x - 1)**2 + (y - 2)**2 and (x - 3)**2 + (y - 1)**2 are two structures, two kernels.
    """

    expressions: tuple[sp.Expr, ...]
    alphas: tuple[sp.Symbol, ...]
    betas: tuple[sp.Symbol, ...]
    constants: tuple[float, ...]

    @classmethod
    def of(cls, constraints: list[Constraint], exprs: list[sp.Expr]) -> AbstractSet:
        import sympy as sp

        values: list[float] = []

        def symbol(value) -> sp.Symbol:
            values.append(float(value))
            return sp.Symbol(f"{CONSTANT_PREFIX}{len(values) - 1}", real=True)

        def lift(e: sp.Expr) -> sp.Expr:
            """Each Float occurrence its own symbol (equal values too: a coincidence changes nothing)."""
            if isinstance(e, sp.Float):
                return symbol(e)
            if not e.args or not any(a.has(sp.Float) for a in e.args):
                return e
            return e.func(*[lift(a) for a in e.args])

        abstract = tuple(lift(e) for e in exprs)
        alphas = tuple(symbol(c.alpha) for c in constraints)
        betas = tuple(symbol(c.beta) for c in constraints)
        return cls(abstract, alphas, betas, tuple(values))

    def key(self) -> str:
        """Hash of the structure (not the numbers) and of every kernel source."""
        import sympy as sp

        text = repr([sp.srepr(e) for e in self.expressions])
        return hashlib.sha256(f"{KERNELS_DIGEST}\n{len(self.constants)}\n{text}".encode()).hexdigest()[:32]

    def derive(self) -> list[tuple[list, sp.Expr, sp.Expr, sp.Expr]]:
        J = symbolic_jacobian()
        return [
            derive_rows(e, Constraint(f"c{i}", str(e), a, b), J)  # alpha, beta as symbols
            for i, (e, a, b) in enumerate(zip(self.expressions, self.alphas, self.betas, strict=True))
        ]


def make_printer(printer_class):
    """The kernel printer, strict where sympy has the setting (1.13 and later: an expression
    Python cannot print raises).  Older sympy (Ubuntu noble's python3-sympy) refuses the
    unknown setting, so it is left out there; what such a printer cannot print is then
    refused by generate_source (printer._not_supported)."""
    settings = {"fully_qualified_modules": True}
    if "strict" in getattr(printer_class, "_default_settings", {}):
        settings["strict"] = True
    return printer_class(settings)


def generate_source(abstract: AbstractSet) -> str:
    """The generated module's source: the rows of derive_rows printed, after common subexpressions."""
    import sympy as sp

    rows = abstract.derive()
    outputs = [e for A_row, b, value, rate in rows for e in (*A_row, b, value, rate)]
    replacements, reduced = sp.cse(outputs)
    printer = make_printer(_kernel_printer())
    lines = [f"    {symbol} = {printer.doprint(expr)}" for symbol, expr in replacements]
    for k, expr in enumerate(reduced):
        lines.append(f"    out[{k // ROW_SIZE}, {k % ROW_SIZE}] = {printer.doprint(expr)}")
    if getattr(printer, "_not_supported", None):
        raise ConstraintError(f"cannot compile: {', '.join(sorted(map(str, printer._not_supported)))}")
    unpack = [f"    {CONSTANT_PREFIX}{j} = k[{j}]" for j in range(len(abstract.constants))]
    description = "\n".join(
        f"{e} = 0 (alpha {a}, beta {b})"
        for e, a, b in zip(abstract.expressions, abstract.alphas, abstract.betas, strict=True)
    )
    return GENERATED_TEMPLATE.format(
        description=description, m=len(abstract.expressions), unpack="\n".join(unpack), body="\n".join(lines)
    )


def _with_path(constraints: list[Constraint], path) -> list[Constraint]:
    # path.constraints() (ship_controller.path.PathSpec) rather than importing path, which
    # builds its constraints from this module: the dependency runs one way.
    return list(constraints) if path is None else list(constraints) + path.constraints()


def _text_key(constraints: list[Constraint], path) -> str:
    """Hash of a set's text (names, expressions, alpha, beta; the path group) and KERNELS_DIGEST."""
    text = [[c.name, c.expression, repr(c.alpha), repr(c.beta)] for c in constraints]
    spec = None if path is None else [repr(v) for v in dataclasses.astuple(path)]
    return hashlib.sha256(f"{KERNELS_DIGEST}\n{json.dumps([text, spec])}".encode()).hexdigest()[:32]


def _write_replace(path: Path, text: str) -> None:
    """Write `path` atomically (a reader sees the old file or the new one, never a part)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _write_once(path: Path, source: str) -> None:
    """Write `path` atomically unless it exists (never rewritten: numba's cache keys on its mtime)."""
    if path.exists():
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".py")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(source)
        os.link(tmp, path)  # atomic, and never over a file another process wrote meanwhile
    except FileExistsError:
        pass
    finally:
        os.unlink(tmp)


MAX_GENERATED_SETS = 256  # generated sets kept in generated_dir() (~0.4 MB each with numba's cache)
PRUNE_AGE_S = 3600.0  # only sets written more than this long ago are pruned


def prune_generated(folder: Path, keep: int = MAX_GENERATED_SETS) -> int:
    """Delete the oldest generated sets (source and numba cache) beyond `keep`; the number deleted.

    A pruned set is derived and compiled again when next used; sets younger than
    PRUNE_AGE_S stay (another process may be importing one)."""
    import time

    try:
        sources = sorted(folder.glob("ship_constraints_*.py"), key=lambda p: p.stat().st_mtime)
    except OSError:
        return 0
    deleted = 0
    now = time.time()
    for path in sources[: max(len(sources) - keep, 0)]:
        try:
            if now - path.stat().st_mtime < PRUNE_AGE_S:
                continue
            for cached in (folder / "__pycache__").glob(f"{path.stem}.*"):
                cached.unlink(missing_ok=True)
            path.unlink(missing_ok=True)
            deleted += 1
        except OSError:
            continue
    return deleted


def load_kernels(abstract: AbstractSet, names: list[str]):
    """The generated kernel module of a constraint set's structure: imported if written before,
    else derived, written and imported.  Where generated_dir() is not writable, a temporary
    folder (no cache)."""
    name = f"ship_constraints_{abstract.key()}"
    if name in sys.modules:
        return sys.modules[name]
    folder = generated_dir()
    path = folder / f"{name}.py"
    if not path.exists():
        try:
            source = generate_source(abstract)
        except Exception as exc:  # a function the printer cannot write (e.g. the DiracDelta of d2|x|/dx2)
            raise ConstraintError(f"constraints {names}: cannot compile: {exc}") from exc
        try:
            _write_once(path, source)
            prune_generated(folder)
        except OSError:
            path = Path(tempfile.mkdtemp(prefix="ship_constraints-")) / f"{name}.py"
            _write_once(path, source)
    return _import_generated(name, path)


def _import_generated(name: str, path: Path):
    """Import the generated module `name` from `path` (once per process)."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


@dataclass
class ConstraintEvaluation:
    """One ship (evaluate): A (m, 6), b, value, rate (m,); N ships: a leading axis of N."""

    A: Array  # m x 6
    b: Array  # m
    value: Array  # m: h (or g)
    rate: Array  # m: h_dot (0 for velocity-level)

    @classmethod
    def from_rows(cls, rows: Array) -> ConstraintEvaluation:
        """Views of the kernels' rows (..., m, ROW_SIZE)."""
        return cls(rows[..., :6], rows[..., R_B], rows[..., R_VALUE], rows[..., R_RATE])


class CompiledConstraints:
    """A set of constraints compiled to one kernel of (eta, nu, t) (module docstring).

    `kernels` is the generated module: kernels.batch_evaluate(eta (N, 6), nu (N, 6), t (N,),
    constants) -> (N, m, 9) rows [A, b, value, rate], and kernels.batch_control_step
    (control_law).  `constants` (1, K) are the set's numbers (AbstractSet), (N, K) after stack.
    """

    def __init__(self, constraints: list[Constraint]) -> None:
        if not constraints:
            raise ConstraintError("no constraints given")
        names = [c.name for c in constraints]
        if len(set(names)) != len(names):
            raise ConstraintError(f"constraint names must be unique, got {names}")
        self.constraints = list(constraints)
        exprs = [parse_constraint(c) for c in constraints]
        self.velocity_level = [is_velocity_level(e) for e in exprs]
        self.m = len(constraints)
        abstract = AbstractSet.of(self.constraints, exprs)
        self.constants = np.array(abstract.constants, dtype=float).reshape(1, -1)
        self.kernels = load_kernels(abstract, names)
        self.evaluate(np.zeros(6), np.zeros(6), 0.0)  # compile or load now, not at the first step

    @classmethod
    def cached(cls, constraints: list[Constraint], path=None) -> CompiledConstraints:
        """CompiledConstraints(constraints + the path group's), loaded without sympy if this text was
        compiled before (module docstring); path: a ship_controller.path.PathSpec or None.

        The index (set_<key>.json in generated_dir()) is keyed by every name, expression, alpha,
        beta and path parameter, and KERNELS_DIGEST; it is written only after the set was parsed,
        checked and compiled, so a set that is refused is never in it.  A constraint given as a
        sympy expression (Constraint.symbolic) is not cacheable by its text: built as before.
        """
        if any(c.symbolic is not None for c in constraints):
            return cls(_with_path(constraints, path))
        key = _text_key(constraints, path)
        folder = generated_dir()
        index = folder / f"set_{key}.json"
        try:
            entry = json.loads(index.read_text())
            module = folder / f"{entry['module']}.py"
            if module.exists():
                return cls._from_index(entry, module)
        except (OSError, ValueError, KeyError, TypeError):
            pass  # not built before, or unreadable: build it
        compiled = cls(_with_path(constraints, path))
        entry = {
            "module": compiled.kernels.__name__,
            "constraints": [[c.name, c.expression, c.alpha, c.beta] for c in compiled.constraints],
            "velocity_level": compiled.velocity_level,
            "constants": compiled.constants[0].tolist(),
        }
        if Path(compiled.kernels.__file__).parent == folder:  # not a temporary folder
            try:
                _write_replace(index, json.dumps(entry))
            except OSError:
                pass
        return compiled

    @classmethod
    def _from_index(cls, entry: dict, module_path: Path) -> CompiledConstraints:
        self = cls.__new__(cls)
        self.constraints = [Constraint(n, e, float(a), float(b)) for n, e, a, b in entry["constraints"]]
        self.velocity_level = [bool(v) for v in entry["velocity_level"]]
        self.m = len(self.constraints)
        self.constants = np.array(entry["constants"], dtype=float).reshape(1, -1)
        self.kernels = _import_generated(entry["module"], module_path)
        if self.kernels.M != self.m:
            raise ValueError("index and module disagree")
        self.evaluate(np.zeros(6), np.zeros(6), 0.0)
        return self

    @classmethod
    def stack(cls, sets: list[CompiledConstraints]) -> CompiledConstraints:
        """One set for N ships from N sets of the same structure (the same kernels; numbers per ship:
        constants (N, K)), e.g. a sweep over a curve's position, the speed or alpha and beta."""
        first = sets[0]
        if any(s.kernels is not first.kernels for s in sets):
            raise ConstraintError("stack: the sets differ in more than their numbers")
        stacked = copy.copy(first)
        stacked.constants = np.ascontiguousarray(np.vstack([s.constants for s in sets]))
        stacked.sets = list(sets)
        return stacked

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.constraints]

    def evaluate(self, eta: Array, nu: Array, t: float) -> ConstraintEvaluation:
        """One ship: eta, nu (6,) -> A (m, 6), b, value, rate (m,)."""
        return ConstraintEvaluation.from_rows(
            self.evaluate_rows(np.asarray(eta)[None], np.asarray(nu)[None], t)[0]
        )

    def evaluate_batch(self, eta: Array, nu: Array, t: float | Array) -> ConstraintEvaluation:
        """N ships: eta, nu (N, 6), t scalar or (N,) -> A (N, m, 6), b, value, rate (N, m)."""
        return ConstraintEvaluation.from_rows(self.evaluate_rows(eta, nu, t))

    def evaluate_rows(self, eta: Array, nu: Array, t: float | Array) -> Array:
        """(N, m, ROW_SIZE) rows [A (6), b, value, rate] of N ships."""
        eta = np.ascontiguousarray(eta, dtype=np.float64)
        nu = np.ascontiguousarray(nu, dtype=np.float64)
        t = np.ascontiguousarray(np.broadcast_to(np.asarray(t, dtype=np.float64), eta.shape[:1]))
        return self.kernels.batch_evaluate(eta, nu, t, self.constants)
