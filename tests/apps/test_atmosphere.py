"""The atmosphere in flight: MIL-F-8785C's low-altitude turbulence and a discrete gust."""

import math

import numpy as np
import pytest

from flightfaux import scenarios
from flightfaux.apps.flight import fly
from flightfaux.apps.replay import read_telemetry
from flightfaux.plants.jsbsim import FT_M
from flightfaux.scenarios.schema import CONTROL_HZ

KNOT_MPS = 1852.0 / 3600.0
# MIL-F-8785C's wind speed at 20 ft, W20, of its low-altitude model by severity.
W20_KNOTS = {"light": 15.0, "moderate": 30.0}
WIND = ("wind_north_mps", "wind_east_mps", "wind_down_mps")


def straight(altitude_m, duration_s, atmosphere, telemetry_hz=20):
    return scenarios.parse(f"""
[flight]
altitude_m = {altitude_m}
duration_s = {duration_s}
telemetry_hz = {telemetry_hz}
[maneuver]
kind = "straight"
[atmosphere]
{atmosphere}
""", "test.toml")


def wind_rows(scenario, out_dir):
    s = fly(scenario, out_dir)
    assert s["completed"], s["failure"]
    cols, rows = read_telemetry(out_dir / "telemetry.csv")
    return rows[:, cols.index("t_s")], rows[:, [cols.index(c) for c in WIND]]


@pytest.mark.parametrize("severity", ["light", "moderate"])
def test_turbulence_at_150_m_has_the_low_altitude_intensity(severity, tmp_path):
    h_m = 150.0
    t, wind = wind_rows(straight(h_m, 60, f'kind = "turbulent"\nseverity = "{severity}"'), tmp_path)
    # MIL-F-8785C's low-altitude model (h < 1000 ft above the ground; JSBSim takes the height
    # above sea level, and its terrain here is at sea level): sigma_w = 0.1 W20,
    # sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h_ft)^0.4.  With no steady wind JSBSim's
    # u, v, w axes are north, east, down.
    h_ft = h_m / FT_M
    sigma_w = 0.1 * W20_KNOTS[severity] * KNOT_MPS
    sigma_u = sigma_w / (0.177 + 0.000823 * h_ft) ** 0.4
    # From 10 s on (the filters start at rest, with time constants up to L_u / V = 7 s): 50 s
    # at 40 m/s span 7 of u's scale lengths L_u = h_ft / (0.177 + 0.000823 h_ft)^1.2 = 290 m
    # and 13 of w's (L_w = h = 150 m).  A variance estimated over T from a process correlated
    # over tau errs by sqrt(2 tau / T) relative, about 0.5 for u: its rms by about 0.25.  A
    # factor of two either way is 2-4 such errors, and still tells the low-altitude intensity
    # from none (the intensity was 0 below 1000 ft before W20 was set).
    rms = np.sqrt(np.mean(wind[t >= 10.0] ** 2, axis=0))
    for got, expected in zip(rms, (sigma_u, sigma_u, sigma_w)):
        assert expected / 2 <= got <= 2 * expected, (rms, sigma_u, sigma_w)


def test_a_gust_is_a_one_minus_cosine_pulse_in_uniform_air(tmp_path):
    t0, T, A = 2.0, 2.0, 5.0
    gust = f"[[atmosphere.gusts]]\nstart_s = {t0}\nduration_s = {T}\neast_mps = {A}\n"
    t, wind = wind_rows(straight(1000, 6, gust, telemetry_hz=CONTROL_HZ), tmp_path)
    # JSBSim samples the profile from the run of the gust's start step on, so the row at t
    # (read before that step's run) holds the profile at t - dt: the comparison is shifted by
    # one step, and then exact to the telemetry's 12 digits.
    tau = t - t0 - 1.0 / CONTROL_HZ
    expected = np.where((tau >= 0) & (tau <= T), 0.5 * A * (1.0 - np.cos(2 * math.pi * tau / T)),
                        0.0)  # nothing before and after
    assert expected.max() == A  # the row of the gust's middle is there
    np.testing.assert_allclose(wind[:, 1], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(wind[:, [0, 2]], 0.0, atol=1e-9)
