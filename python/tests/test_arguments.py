"""Arguments of the Python functions: a single value where a list is expected, a string
where a list of strings is, an empty grid, a value of the wrong type. Each is either
taken as the one value it is or refused with an error that names the argument."""

from __future__ import annotations

import numpy as np
import pytest

import auxlayer
from conftest import PAPER


@pytest.fixture(scope="module")
def sc():
    return auxlayer.Scenario.from_file(PAPER, {"t_end": 1.0})


@pytest.mark.parametrize("value", [2.5, np.float64(2.5), np.array(2.5), 5])
def test_a_single_value_in_a_grid_is_one_point(sc, value):
    df = auxlayer.sweep(sc, {"auxiliary.beta": value})
    assert len(df) == 1
    assert df["beta"].tolist() == [float(value)]
    assert df["auxiliary.beta"].tolist() == [value.item() if isinstance(value, np.generic | np.ndarray) else value]


def test_a_string_in_a_grid_is_one_value_not_its_letters(sc):
    df = auxlayer.sweep(sc, {"trigger.norm": "spectral", "auxiliary.beta": [1.0, 2.0]})
    assert df["trigger.norm"].tolist() == ["spectral", "spectral"]
    for beta, row in zip([1.0, 2.0], df.to_dict("records")):
        one = auxlayer.flatten(sc.with_overrides({"trigger.norm": "spectral", "auxiliary.beta": beta}).run().summary)
        for k in ["events.physical.count", "events.auxiliary.count", "final.x_avg"]:
            assert row[k] == one[k]


@pytest.mark.parametrize(
    "grid, exc, words",
    [
        ({"auxiliary.beta": []}, ValueError, "grid['auxiliary.beta'] is empty"),
        ([], ValueError, "grid is an empty list"),
        ({}, ValueError, "grid is an empty dict"),
        ({"auxiliary.beta": None}, TypeError, "grid['auxiliary.beta'] is None"),
        ({"auxiliary.beta": object()}, TypeError, "grid['auxiliary.beta'] = <object"),
        (None, TypeError, "grid = None"),
        (5, TypeError, "grid = 5 (int)"),
        ("auxiliary.beta=1", TypeError, "grid = 'auxiliary.beta=1' (str)"),
        ([{"auxiliary.beta": 1.0}, 2], TypeError, "grid[1] = 2"),
        ({1: [1.0]}, TypeError, "grid key 1 (int)"),
    ],
)
def test_a_grid_that_is_no_grid_names_what_is_wrong(sc, grid, exc, words):
    with pytest.raises(exc) as e:
        auxlayer.sweep(sc, grid)
    assert words in str(e.value)


@pytest.mark.parametrize(
    "overrides, words",
    [
        ({"auxiliary.beta": None}, "overrides['auxiliary.beta']: None"),
        (5, "overrides = 5 (int)"),
        ([3], "override 3 (int)"),
        ({3: 1.0}, "overrides key 3 (int)"),
    ],
)
def test_overrides_of_the_wrong_type_name_the_key(sc, overrides, words):
    with pytest.raises(TypeError) as e:
        sc.with_overrides(overrides)
    assert words in str(e.value)


def test_compare_takes_one_protocol_as_a_string(sc):
    df = auxlayer.compare(sc, "w-msr")
    assert df["protocol"].tolist() == ["w-msr"]


@pytest.mark.parametrize(
    "kwargs, exc, words",
    [
        ({"protocols": ["bogus"]}, ValueError, "protocols: 'bogus' is not a protocol: expected one of auxiliary"),
        ({"protocols": []}, ValueError, "protocols is empty"),
        ({"band": "x"}, TypeError, "band = 'x' (str)"),
        ({"band": -1.0}, ValueError, "band = -1.0: expected a finite number > 0"),
        ({"band": float("nan")}, ValueError, "band = nan: expected a finite number > 0"),
        ({"band": 0}, ValueError, "band = 0: expected a finite number > 0"),
    ],
)
def test_compare_refuses_bad_arguments_by_name(sc, kwargs, exc, words):
    with pytest.raises(exc) as e:
        auxlayer.compare(sc, **kwargs)
    assert words in str(e.value)


@pytest.mark.parametrize(
    "points, exc, words",
    [
        (2.5, TypeError, "sweep_points = 2.5 (float): expected an integer of at least 3"),
        ("3", TypeError, "sweep_points = '3' (str)"),
        (True, TypeError, "sweep_points = True (bool)"),
        (1, auxlayer.AuxlayerError, "sweep_points = 1: expected an integer of at least 3"),
        (2, auxlayer.AuxlayerError, "sweep_points = 2: expected an integer of at least 3"),
    ],
)
def test_reproduce_refuses_a_bad_sweep_points_by_name(tmp_path, points, exc, words):
    with pytest.raises(exc) as e:
        auxlayer.reproduce(tmp_path / "out", sweep_points=points)
    assert words in str(e.value)
    assert not (tmp_path / "out").exists()
