"""Sailing a planar curve: the path, heading and speed constraints of the `path` group (MATH.md).

The paper's constraints (roll, x^2 - y) hold the ship on the curve but say nothing about
progress: from rest, the Q^c of least M^-1-norm takes it onto the curve and stops it.  A
`path` group turns a curve f(x, y) = 0 (NED x north, y east, m; the constraint language of
constraints.py) into three constraints that the fundamental equation meets together with
the user's own (roll):

- path     f(x, y) = 0                                   holonomic, alpha, beta (eq. 22)
- heading  h = cos(psi) t_y - sin(psi) t_x = sin(psi_t - psi) = 0
                                                         holonomic, heading_alpha, heading_beta
- speed    g = t . p_dot - U = 0,  p_dot = (R(Theta) nu_1)_xy   (along_path, the default)
        or g = u - U = 0                                 (surge)       velocity level, speed_beta

with the unit tangent t = d (f_y, -f_x) / |grad f| (d = direction, +1 or -1) and psi_t its
angle.  The heading is written as the cross product of the heading and the tangent: it has
no +-pi wrap and is smooth everywhere grad f != 0.  It is also zero at psi = psi_t + pi, and
that equilibrium is as stable as psi_t: a ship started more than 90 deg off the tangent turns
to the nearer of the two, psi_t + pi, and then sails the set direction *astern* at U (with
the along-path speed; with `surge` it sails forward the other way along the curve).  Start on
the tangent, or choose `direction` so that the start heading is within 90 deg of it.

Why along-path speed by default: the path row is n . R (n = grad f) and the along-path speed
row t . R, orthogonal in the horizontal plane for every heading, so the two never become
dependent; the surge row e_1 is parallel to the path row whenever the heading is 90 deg off
the tangent.  On the tangent both give the same motion (docs/controller.md has the measurement).

sympy derives everything once; the small numpy functions below (tangent, heading residual,
cross-track error) are what the analysis uses on recorded tracks, the same formulas the
symbolic constraints are built from.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .constraints import Constraint, ConstraintError, parse_constraint, symbolic_jacobian

if TYPE_CHECKING:
    import sympy as sp

SPEED_CONSTRAINTS = ("along_path", "surge")
PATH_CONSTRAINT_NAMES = ("path", "heading", "speed")


@dataclass(frozen=True)
class PathSpec:
    """A path group: the curve, speed and direction, and the Baumgarte gains of its constraints.

    Default gains: critically damped pairs (alpha = w^2, beta = 2 w) with w = 1 rad/s for the
    path and the heading, and a first-order speed loop of 1 s.
    """

    curve: str  # f(x, y), = 0
    speed: float = 1.0  # U, m/s
    direction: int = 1  # +1 or -1: along d (f_y, -f_x)
    alpha: float = 1.0  # 1/s^2, path
    beta: float = 2.0  # 1/s, path
    heading_alpha: float = 1.0
    heading_beta: float = 2.0
    speed_beta: float = 1.0  # 1/s
    speed_constraint: str = "along_path"  # or "surge"

    def constraints(self) -> list[Constraint]:
        """path_constraints(self): what CompiledConstraints.cached adds to a set for this group."""
        return path_constraints(self)


# The `path.*` parameters of a node that sails a curve (controller_node, baseline_controller_node):
# name, description, range or choices; the defaults are PathSpec's.  path.curve comes first.
PATH_PARAMETERS = (
    ("speed", "U, m/s along the path", (0.0, 50.0)),
    ("direction", "+1 or -1: along d (df/dy, -df/dx)", (-1, 1)),
    ("alpha", "path f = 0: alpha, 1/s^2 (eq. 22)", (0.0, 1e6)),
    ("beta", "path f = 0: beta, 1/s (eq. 22)", (0.0, 1e6)),
    ("heading_alpha", "heading to the tangent: alpha, 1/s^2", (0.0, 1e6)),
    ("heading_beta", "heading to the tangent: beta, 1/s", (0.0, 1e6)),
    ("speed_beta", "speed: g_dot + beta g = 0, 1/s", (0.0, 1e6)),
    ("speed_constraint", "along_path: t . p_dot = U; surge: u = U", SPEED_CONSTRAINTS),
)


def declare_path(declare) -> PathSpec | None:
    """The `path` group from a node's parameters: declare(name, default, description, low=,
    high=, choices=) -> value (ship_graph.parameters.declare bound to the node); None when
    path.curve is empty."""
    defaults = PathSpec("")
    curve = declare("path.curve", "", "f(x, y) = 0 in NED x, y (m) to sail along; empty: no path group")
    values = {}
    for name, description, limits in PATH_PARAMETERS:
        default = getattr(defaults, name)
        if isinstance(default, str):
            values[name] = declare(f"path.{name}", default, description, choices=limits)
        else:
            values[name] = declare(f"path.{name}", default, description, *limits)
    if not curve.strip():
        return None
    return PathSpec(curve, **values)


# --- formulas, for sympy expressions and numpy arrays alike ------------------------------------


def unit_tangent(fx, fy, direction, sqrt=np.sqrt):
    """t = d (f_y, -f_x) / |grad f|: (t_x, t_y)."""
    norm = sqrt(fx * fx + fy * fy)
    return direction * fy / norm, -direction * fx / norm


def heading_residual(cos_psi, sin_psi, tx, ty):
    """cos(psi) t_y - sin(psi) t_x = sin(psi_t - psi): the heading constraint h."""
    return cos_psi * ty - sin_psi * tx


def along_path_speed(tx, ty, x_dot, y_dot):
    """t . p_dot: the speed along the curve."""
    return tx * x_dot + ty * y_dot


# --- the symbolic constraints ------------------------------------------------------------------


def curve_expression(curve: str) -> sp.Expr:
    """f(x, y) of path.curve in sympy; a ConstraintError unless it is a curve in x and y."""
    from .constraints import ETA

    expr = parse_constraint(Constraint("path", curve))
    x, y = ETA[0], ETA[1]
    others = expr.free_symbols - {x, y}
    if others:
        names = ", ".join(sorted(str(s) for s in others))
        raise ConstraintError(f"path.curve '{curve}': a curve f(x, y) may use x and y only, not {names}")
    if not ({x, y} & expr.free_symbols):
        raise ConstraintError(f"path.curve '{curve}': f does not depend on x or y")
    return expr


def path_constraints(spec: PathSpec) -> list[Constraint]:
    """The path, heading and speed constraints of a path group, as Constraints carrying sympy."""
    if spec.direction not in (1, -1):
        raise ConstraintError(f"path.direction must be +1 or -1, got {spec.direction}")
    if spec.speed_constraint not in SPEED_CONSTRAINTS:
        raise ConstraintError(
            f"path.speed_constraint '{spec.speed_constraint}': one of {', '.join(SPEED_CONSTRAINTS)}"
        )
    if not all(np.isfinite([spec.speed, spec.alpha, spec.beta, spec.heading_alpha, spec.heading_beta])):
        raise ConstraintError("path: speed and gains must be finite")
    import sympy as sp

    from .constraints import ETA, NU

    f = curve_expression(spec.curve)
    x, y, psi = ETA[0], ETA[1], ETA[5]
    fx, fy = sp.diff(f, x), sp.diff(f, y)
    tx, ty = unit_tangent(fx, fy, spec.direction, sqrt=sp.sqrt)
    heading = heading_residual(sp.cos(psi), sp.sin(psi), tx, ty)
    if spec.speed_constraint == "surge":
        speed = NU[0] - spec.speed
        speed_text = f"u - {spec.speed:g}"
    else:
        p_dot = symbolic_jacobian()[:3, :3] * sp.Matrix(NU[:3])
        speed = along_path_speed(tx, ty, p_dot[0], p_dot[1]) - spec.speed
        speed_text = f"t . p_dot - {spec.speed:g}"
    d = "+" if spec.direction > 0 else "-"
    return [
        Constraint("path", spec.curve, spec.alpha, spec.beta, symbolic=f),
        Constraint(
            "heading",
            f"cos(psi) t_y - sin(psi) t_x, t = {d}(f_y, -f_x)/|grad f| of {spec.curve}",
            spec.heading_alpha,
            spec.heading_beta,
            symbolic=heading,
        ),
        Constraint("speed", speed_text, 0.0, spec.speed_beta, symbolic=speed),
    ]


# --- numpy: the curve as the analysis sees it (f, gradient: ship_recorder.frames.path_function) ---


def closest_points(f, gradient, xs, ys, iterations: int = 8):
    """The points of f = 0 nearest to (xs, ys): alternate a Newton step onto the curve,
    q <- q - f grad f / |grad f|^2, with a step along the tangent that removes the tangential
    part of p - q (the foot of the perpendicular), ending on the curve.  Converges
    quadratically from points within the curve's radius of curvature."""
    px, py = np.asarray(xs, float), np.asarray(ys, float)
    qx, qy = px.copy(), py.copy()
    for k in range(iterations + 1):
        value = f(qx, qy)
        gx, gy = gradient(qx, qy)
        norm2 = gx * gx + gy * gy
        step = np.where(norm2 > 0, value / np.where(norm2 > 0, norm2, 1.0), 0.0)
        qx, qy = qx - step * gx, qy - step * gy
        if k == iterations:
            break
        gx, gy = gradient(qx, qy)
        tx, ty = unit_tangent(gx, gy, 1.0)
        along = _nan_to_num((px - qx) * tx + (py - qy) * ty)
        qx, qy = qx + along * _nan_to_num(tx), qy + along * _nan_to_num(ty)
    return qx, qy


def _nan_to_num(a):
    """np.nan_to_num(a), without its four passes when every value is finite (the baselines' hot path)."""
    return a if np.isfinite(a).all() else np.nan_to_num(a)


def cross_track_error(f, gradient, xs, ys, iterations: int = 8):
    """Signed distance to the curve (the sign of f): |p - q| with q the nearest point."""
    qx, qy = closest_points(f, gradient, xs, ys, iterations)
    return np.sign(f(np.asarray(xs, float), np.asarray(ys, float))) * np.hypot(xs - qx, ys - qy)


def heading_error(f_gradient, xs, ys, psi, direction):
    """psi_t - psi in (-pi, pi]: the angle from the heading to the unit tangent at (xs, ys)."""
    gx, gy = f_gradient(xs, ys)
    tx, ty = unit_tangent(gx, gy, direction)
    c, s = np.cos(psi), np.sin(psi)
    return np.arctan2(heading_residual(c, s, tx, ty), c * tx + s * ty)
