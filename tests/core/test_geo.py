"""Local ENU metres <-> WGS84: round trips and distances checked against known degree lengths."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmctl.core.geo import LocalFrame

_A = 6378137.0
_E2 = (1 / 298.257223563) * (2 - 1 / 298.257223563)


def metres_per_deg_lat(lat_deg: float) -> float:
    """Meridian arc per degree (radius of curvature M), an independent closed form."""
    s = math.sin(math.radians(lat_deg))
    return math.pi / 180 * _A * (1 - _E2) / (1 - _E2 * s * s) ** 1.5


def metres_per_deg_lon(lat_deg: float) -> float:
    s = math.sin(math.radians(lat_deg))
    return math.pi / 180 * _A * math.cos(math.radians(lat_deg)) / math.sqrt(1 - _E2 * s * s)


GENOA = LocalFrame(44.4056, 8.9463, 50.0)


def test_origin_maps_to_itself():
    lat, lon, alt = GENOA.to_global(0.0, 0.0, 0.0)
    assert lat == pytest.approx(44.4056, abs=1e-12)
    assert lon == pytest.approx(8.9463, abs=1e-12)
    assert alt == pytest.approx(50.0, abs=1e-6)
    assert GENOA.to_local(44.4056, 8.9463, 50.0) == pytest.approx((0, 0, 0), abs=1e-6)


@pytest.mark.parametrize("lat0", [0.0, 44.4056, -33.9, 70.0])
def test_known_degree_lengths(lat0):
    f = LocalFrame(lat0, 10.0, 0.0)
    d = 0.001  # degrees: ~111 m, small enough that arc and chord agree to well under a mm
    east, north, up = f.to_local(lat0, 10.0 + d, 0.0)
    assert east == pytest.approx(d * metres_per_deg_lon(lat0), abs=2e-3)
    assert north == pytest.approx(0.0, abs=0.01)  # the parallel curves away from the east axis
    east, north, up = f.to_local(lat0 + d, 10.0, 0.0)
    assert north == pytest.approx(d * metres_per_deg_lat(lat0 + d / 2), abs=2e-3)
    assert east == pytest.approx(0.0, abs=1e-9)


def test_axes_east_north_up():
    lat, lon, alt = GENOA.to_global(100.0, 0.0, 0.0)
    assert lon > 8.9463 and lat == pytest.approx(44.4056, abs=1e-5)
    lat, lon, alt = GENOA.to_global(0.0, 100.0, 0.0)
    assert lat > 44.4056 and lon == pytest.approx(8.9463, abs=1e-12)
    lat, lon, alt = GENOA.to_global(0.0, 0.0, 10.0)
    assert alt == pytest.approx(60.0, abs=1e-6)
    # the earth curves away below a horizontal kilometre: about d^2 / (2 R) = 7.8 cm
    _, _, alt = GENOA.to_global(1000.0, 0.0, 0.0)
    assert alt - 50.0 == pytest.approx(1000.0**2 / (2 * 6.38e6), rel=0.01)


def test_distance_on_the_mission_map_is_preserved():
    """Two points of a 70 m map, 50 m apart locally, are 50 m apart on the ellipsoid (ECEF chord)."""
    a = GENOA.to_global(10.0, 20.0, 10.0)
    b = GENOA.to_global(40.0, 60.0, 10.0)
    xa, ya, _ = GENOA.to_local(*a)
    xb, yb, _ = GENOA.to_local(*b)
    assert math.hypot(xb - xa, yb - ya) == pytest.approx(50.0, abs=1e-6)
    # and the latitude difference alone matches the meridian length
    assert (b[0] - a[0]) * metres_per_deg_lat(44.4056) == pytest.approx(40.0, abs=0.01)


@settings(max_examples=300, deadline=None)
@given(
    lat0=st.floats(-80, 80), lon0=st.floats(-179, 179), alt0=st.floats(-100, 3000),
    x=st.floats(-2000, 2000), y=st.floats(-2000, 2000), up=st.floats(-50, 500),
)
def test_round_trip_local_global_local(lat0, lon0, alt0, x, y, up):
    f = LocalFrame(lat0, lon0, alt0)
    back = f.to_local(*f.to_global(x, y, up))
    assert back == pytest.approx((x, y, up), abs=1e-5)  # 10 micrometres over 2 km


@settings(max_examples=200, deadline=None)
@given(lat0=st.floats(-80, 80), lon0=st.floats(-179, 179),
       dlat=st.floats(-0.01, 0.01), dlon=st.floats(-0.01, 0.01), alt=st.floats(0, 500))
def test_round_trip_global_local_global(lat0, lon0, dlat, dlon, alt):
    f = LocalFrame(lat0, lon0, 20.0)
    lat, lon, h = f.to_global(*f.to_local(lat0 + dlat, lon0 + dlon, alt))
    assert lat == pytest.approx(lat0 + dlat, abs=1e-10)
    assert lon == pytest.approx(lon0 + dlon, abs=1e-10)
    assert h == pytest.approx(alt, abs=1e-5)
