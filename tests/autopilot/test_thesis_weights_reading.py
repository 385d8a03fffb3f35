"""What weights = "thesis" flies: (7.46)-(7.49) with R2,out's block on p q r read as 1.5e3 I3
(printed 1.5e-3 I3), at 6 kHz.  The thesis's four flights, held to its figures' axes and the
sentences of Sections 7.4-7.5 (the claims of flightfaux/apps/thesis_flights.py)."""

import pytest

from flightfaux.apps import thesis_flights
from flightfaux.autopilot import dual_loop


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    """The four flights of 120 s, flown once for the tests of this file."""
    out = tmp_path_factory.mktemp("reading")
    return {(case, law): thesis_flights.flight(case, law, "thesis", out / f"{case}-{law}")
            for case in thesis_flights.CASES for law in thesis_flights.LAWS}


def at_a_limit_percent(flight, name):
    sat = flight["saturation_percent"][name]
    return sat["at_min"] + sat["at_max"]


def test_the_thesis_set_is_the_reading():
    printed, reading = dual_loop.THESIS_WEIGHTS, dual_loop.WEIGHT_SETS["thesis"]
    assert printed.R2_out[2:] == (1.5e-3,) * 3 and reading.R2_out[2:] == (1.5e3,) * 3
    assert (reading.R1_in, reading.R2_in, reading.R1_out, reading.R2_out[:2]) == \
        (printed.R1_in, printed.R2_in, printed.R1_out, printed.R2_out[:2])


@pytest.mark.parametrize("case, law", [(c, l) for c in thesis_flights.CASES
                                       for l in thesis_flights.LAWS])
def test_the_reading_flies_the_turns_with_the_rudder_at_its_limits(flights, case, law):
    f = flights[(case, law)]
    assert f["completed"] and f["control_hz"] == 6000.0
    # What the figures and sentences show: altitude held well within Fig. 7.3's 990-1010 m
    # axis (0.15-1.2 m measured), sideslip within Fig. 7.4's +-5 deg (1.7-4.2 deg), the turn
    # of 200 m within 5 % (199.9-200.6 m in still air, 192 m in turbulence, whose fitted
    # circle follows the air-relative track of a gusty flight).
    assert f["altitude_error_max_m"] < 2.0
    assert f["sideslip_max_deg"] < 5.0
    assert abs(f["turn_radius_m"] - 200.0) < 10.0
    # Where the flights differ from them: the rudder is at its +-25 deg limits on 18-49 % of
    # the steps (the thesis's SDRE rudder swings +-50 deg, its FPRE rudder +-5 deg, never at a
    # limit), the bank passes Fig. 7.4's 40 deg (42-54 deg), and p, q or r pass Fig. 7.5's
    # axes (p 0-40, FPRE 0-20; q and r 0-10 deg/s: 10.8 deg/s the least, FPRE in still air);
    # thrust is at a limit on 93 % of the steps in turbulence.
    fig = f["figures"]
    assert at_a_limit_percent(f, "rudder_rad") > 15.0
    assert fig["phi_deg"][1] > 41.0
    p_axis = 20.0 if law == "fpre" else 40.0
    assert max(abs(v) for v in fig["p_degps"]) > p_axis or \
        max(abs(v) for v in fig["q_degps"] + fig["r_degps"]) > 10.0
    if case == "turbulent":
        assert at_a_limit_percent(f, "thrust_n") > 90.0


def test_in_turbulence_fpre_and_sdre_saturate_thrust_alike(flights):
    # Section 7.5.2.2 has FPRE saturate thrust less than SDRE; here both are at a limit on
    # 93.5 % of the steps, within a percentage point of each other.
    sdre, fpre = (at_a_limit_percent(flights[("turbulent", law)], "thrust_n")
                  for law in ("sdre", "fpre"))
    assert sdre > 90.0 and fpre > 90.0 and abs(sdre - fpre) < 1.0
