"""A model's truth simulation behind the plant contract (the examples' plant)."""

import numpy as np
import pytest

from flightfaux.models import van_der_pol
from flightfaux.plants.base import OK
from flightfaux.plants.model import ALL_LEFT, ModelPlant


def test_save_and_restore_continue_bit_for_bit():
    plant = ModelPlant(van_der_pol.model(), van_der_pol.X0, dt=1e-2)
    u = np.array([0.3])
    for _ in range(50):
        plant.apply(u)
        plant.push()
    snapshot = plant.save()
    ahead = []
    for _ in range(50):
        plant.apply(u)
        plant.push()
        ahead.append(plant.observe().x.copy())
    plant.restore(snapshot)
    again = []
    for _ in range(50):
        plant.apply(u)
        plant.push()
        again.append(plant.observe().x.copy())
    np.testing.assert_array_equal(np.array(again), np.array(ahead))
    plant.reset()
    np.testing.assert_array_equal(plant.observe().x, van_der_pol.X0)


def test_advance_is_the_models_rk4_step():
    model = van_der_pol.model()
    plant = ModelPlant(model, [1.0, -0.5], dt=1e-2)
    plant.apply(np.array([0.2]))
    plant.advance()
    np.testing.assert_array_equal(plant.observe().x, model.step([1.0, -0.5], [0.2], None, 0.0, 1e-2))


def test_a_point_that_stops_being_finite_leaves_with_its_reason():
    plant = ModelPlant(van_der_pol.model(), [[1.0, 0.0], [2.0, 0.0]], dt=1e-2)
    u, status = plant.apply(np.array([[0.0], [np.nan]]))
    assert status == OK and plant.live.tolist() == [0]
    assert plant.push() == 99  # POINTS_LEFT: the loop drops the point from the policy too
    ends = plant.points()
    assert ends[1].failure == "t = 0: control is not finite" and ends[1].steps == 0
    np.testing.assert_array_equal(ends[1].final_x, [2.0, 0.0])
    assert plant.apply(np.array([[np.inf]]))[1] == ALL_LEFT


def test_a_discrete_plant_keeps_its_own_step():
    with pytest.raises(ValueError, match="disagrees"):
        ModelPlant(van_der_pol.model().euler(van_der_pol.TS_S), van_der_pol.X0, dt=1.0)
