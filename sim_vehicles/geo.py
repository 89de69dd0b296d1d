"""Local NED <-> WGS-84 around a home point (flat-earth; exact enough within a few km)."""

from __future__ import annotations

import math
from dataclasses import dataclass

EARTH_RADIUS_M = 6378137.0


@dataclass(frozen=True, slots=True)
class Home:
    lat_deg: float = -35.363262
    lon_deg: float = 149.165237
    alt_m: float = 584.0
    """Altitude above mean sea level, m."""


def ned_to_geodetic(home: Home, north: float, east: float, down: float) -> tuple[float, float, float]:
    lat = home.lat_deg + math.degrees(north / EARTH_RADIUS_M)
    lon = home.lon_deg + math.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(home.lat_deg))))
    return lat, lon, home.alt_m - down


def geodetic_to_ned(home: Home, lat: float, lon: float, alt: float) -> tuple[float, float, float]:
    north = math.radians(lat - home.lat_deg) * EARTH_RADIUS_M
    east = math.radians(lon - home.lon_deg) * EARTH_RADIUS_M * math.cos(math.radians(home.lat_deg))
    return north, east, home.alt_m - alt
