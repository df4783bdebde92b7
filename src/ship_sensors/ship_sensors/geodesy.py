"""Geodetic coordinates about a datum: the plant's local NED plane <-> latitude, longitude, height.

pymap3d (WGS-84 ellipsoid; Hirsch 2018, JOSS 3(23), 580) does the conversions: the local
NED frame of the plant has its origin at the datum (lat0, lon0, h0), tangent to the ellipsoid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d


@dataclass(frozen=True)
class Datum:
    latitude: float  # deg, WGS-84
    longitude: float  # deg
    height: float  # m above the ellipsoid

    def __post_init__(self) -> None:
        if not (-90.0 < self.latitude < 90.0 and -180.0 <= self.longitude <= 180.0):
            raise ValueError(
                f"datum ({self.latitude}, {self.longitude}): latitude in (-90, 90), longitude in [-180, 180]"
            )

    def to_geodetic(self, ned: np.ndarray) -> tuple[float, float, float]:
        """(lat deg, lon deg, h m) of a point given in the datum's NED frame."""
        lat, lon, h = pymap3d.ned2geodetic(
            float(ned[0]), float(ned[1]), float(ned[2]), self.latitude, self.longitude, self.height
        )
        return float(lat), float(lon), float(h)

    def to_ned(self, latitude: float, longitude: float, height: float) -> np.ndarray:
        n, e, d = pymap3d.geodetic2ned(
            latitude, longitude, height, self.latitude, self.longitude, self.height
        )
        return np.array([float(n), float(e), float(d)])
