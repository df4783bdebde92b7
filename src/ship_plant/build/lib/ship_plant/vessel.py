"""Vessel parameter file: load, validate, and assemble the model matrices.

The file (see config/catamaran.yaml) is grouped in sections for the reader; every
field must be present, every unknown field is an error (it is most often a typo).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .kinematics import Array, skew
from .parameter_file import check_value, read_yaml


class VesselParameterError(ValueError):
    """A vessel parameter file is missing a field or holds a bad value."""


# section -> field -> (vector length, 0 for a scalar; lower bound: ">0", ">=0" or None)
_POS, _NONNEG, _ANY = ">0", ">=0", None
_SCHEMA: dict[str, dict[str, tuple[int, str | None]]] = {
    "environment": {"rho_water": (0, _POS), "gravity": (0, _POS), "kinematic_viscosity": (0, _POS)},
    "main_particulars": {
        name: (0, _POS) for name in ("length", "beam_overall", "depth", "draught", "mass", "waterplane_area")
    },
    "assumptions": {
        "resistance_fit_speeds": (2, _POS),
        **{
            name: (0, _POS)
            for name in (
                "waterplane_coefficient",
                "kg_over_depth",
                "roll_gyration_over_beam",
                "pitch_gyration_over_length",
                "yaw_gyration_over_length",
                "sway_time_constant",
                "yaw_time_constant",
                "heave_damping_ratio",
                "roll_damping_ratio",
                "pitch_damping_ratio",
                "drag_coefficient_sway",
                "drag_coefficient_heave",
            )
        },
    },
    "hull_form": {
        name: (0, _POS)
        for name in (
            "displacement",
            "demihull_waterplane_area",
            "demihull_beam",
            "hull_spacing",
            "block_coefficient",
            "wetted_surface",
            "slenderness",
            "form_factor",
        )
    },
    "hydrostatics": {
        name: (0, _POS)
        for name in (
            "kb",
            "waterplane_inertia_transverse",
            "waterplane_inertia_longitudinal",
            "bm_transverse",
            "bm_longitudinal",
            "kg",
            "gm_transverse",
            "gm_longitudinal",
        )
    },
    "rigid_body": {"center_of_gravity": (3, _ANY), "inertia_cg": (3, _POS)},
    # Added mass may be negative (catamaran heave at some frequencies); M must stay positive definite.
    "added_mass": {
        "sway_interaction": (0, _NONNEG),
        "heave_interaction": (0, _NONNEG),
        "diagonal": (6, _ANY),
    },
    "damping": {"linear": (6, _NONNEG), "quadratic": (6, _NONNEG)},
    "windage": {
        "superstructure_length": (0, _NONNEG),
        "superstructure_breadth": (0, _NONNEG),
        "superstructure_height": (0, _NONNEG),
        "frontal_area": (0, _POS),
        "lateral_area": (0, _POS),
        "centroid_height": (0, _ANY),
        "centroid_longitudinal": (0, _ANY),
        "blendermann_coefficients": (5, _POS),
    },
    "morison": {
        "strips_per_hull": (0, _POS),
        "added_mass_coefficients": (3, _NONNEG),
        "drag_coefficients": (3, _NONNEG),
    },
}


@dataclass(frozen=True)
class VesselParameters:
    """The validated contents of a vessel file and the constant matrices of the model."""

    source: str
    values: dict[str, float | tuple[float, ...]]  # every field of the file, by field name
    rigid_body_mass_matrix: Array  # M_RB about CO (Fossen 2021 eq. 3.44)
    added_mass_matrix: Array  # M_A = diag(added_mass.diagonal)
    inertia_origin: Array  # I_o = I_g - m S(r_g)^2, inertia about CO
    linear_damping: Array  # 6 magnitudes, kg/s and kg m^2/s
    quadratic_damping: Array  # 6 magnitudes, kg/m and kg m^2
    restoring_stiffness: Array  # [rho g A_wp, rho g nabla GM_T, rho g nabla GM_L]

    def __getitem__(self, name: str) -> float | tuple[float, ...]:
        """A raw value of the file by field name, e.g. vessel["length"]."""
        return self.values[name]

    @property
    def mass_matrix(self) -> Array:
        """M = M_RB + M_A, symmetric positive definite."""
        return self.rigid_body_mass_matrix + self.added_mass_matrix

    @property
    def mass(self) -> float:
        return float(self.values["mass"])

    @property
    def center_of_gravity(self) -> Array:
        return np.array(self.values["center_of_gravity"], dtype=float)


def default_vessel_file() -> Path:
    """The catamaran of the paper, shipped with the package."""
    return Path(str(resources.files("ship_plant") / "config" / "catamaran.yaml"))


def load_vessel(path: str | Path | None = None) -> VesselParameters:
    """Read and validate a vessel file (the packaged catamaran when path is None or "")."""
    path = Path(path) if path else default_vessel_file()
    return vessel_from_dict(read_yaml(path, "vessel", VesselParameterError), source=str(path))


def vessel_from_dict(data: object, source: str = "<dict>") -> VesselParameters:
    """Validate a parsed vessel file and build the model matrices."""

    def error(where: str, why: str) -> VesselParameterError:
        return VesselParameterError(f"vessel file {source}: {where}: {why}")

    if not isinstance(data, dict):
        raise error("top level", "must be a mapping of sections")
    unknown = sorted(set(data) - set(_SCHEMA))
    if unknown:
        raise error(unknown[0], f"unknown section (expected one of {sorted(_SCHEMA)})")
    values: dict[str, float | tuple[float, ...]] = {}
    for section, spec in _SCHEMA.items():
        body = data.get(section)
        if not isinstance(body, dict):
            raise error(section, "missing section" if body is None else "must be a mapping")
        unknown = sorted(set(body) - set(spec))
        if unknown:
            raise error(f"{section}.{unknown[0]}", "unknown field")
        for name, (length, bound) in spec.items():
            if name not in body:
                raise error(f"{section}.{name}", "missing field")
            why = check_value(body[name], length, bound)
            if why:
                raise error(f"{section}.{name}", why)
            raw = body[name]
            values[name] = float(raw) if length == 0 else tuple(float(x) for x in raw)

    m = float(values["mass"])
    r_g = np.array(values["center_of_gravity"])
    inertia_origin = np.diag(values["inertia_cg"]) - m * skew(r_g) @ skew(r_g)
    M_RB = np.zeros((6, 6))
    M_RB[:3, :3] = m * np.eye(3)
    M_RB[:3, 3:] = -m * skew(r_g)
    M_RB[3:, :3] = m * skew(r_g)
    M_RB[3:, 3:] = inertia_origin
    M_A = np.diag(values["diagonal"])
    M = M_RB + M_A
    if not np.all(np.linalg.eigvalsh(M) > 0):
        raise error("rigid_body, added_mass", "M = M_RB + M_A is not positive definite")
    rho, g = float(values["rho_water"]), float(values["gravity"])
    nabla = float(values["displacement"])
    stiffness = np.array(
        [
            rho * g * float(values["waterplane_area"]),
            rho * g * nabla * float(values["gm_transverse"]),
            rho * g * nabla * float(values["gm_longitudinal"]),
        ]
    )
    return VesselParameters(
        source=source,
        values=values,
        rigid_body_mass_matrix=M_RB,
        added_mass_matrix=M_A,
        inertia_origin=inertia_origin,
        linear_damping=np.array(values["linear"]),
        quadratic_damping=np.array(values["quadratic"]),
        restoring_stiffness=stiffness,
    )
