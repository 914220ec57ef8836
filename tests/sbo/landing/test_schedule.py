"""The i-load schedule (sbo/landing/schedule.py): interpolation in band, refusal outside, the file."""

from __future__ import annotations

import itertools
import tomllib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from alip import ILoads
from sbo.config import ConfigError
from sbo.landing.schedule import ILoadSchedule, OutsideScheduleError

NAMES = ILoads.names()
WEIGHTS = (200_000.0, 215_000.0, 230_000.0)
WINDS = (-10.0, 7.5, 25.0)


def _set(w: float, h: float) -> ILoads:
    """A distinct, valid i-load set per node: landing speed with weight, aim point with wind."""
    nominal = ILoads.nominal().to_dict()
    nominal["v_land_keas"] = 190.0 + (w - 200_000.0) / 3_000.0  # 190 .. 200 KEAS
    nominal["x_aim_ft"] = 1000.0 + 40.0 * h  # 600 .. 2000 ft
    return ILoads.from_dict(nominal)


@pytest.fixture(scope="module")
def schedule() -> ILoadSchedule:
    sets = {(w, h): _set(w, h) for w in WEIGHTS for h in WINDS}
    return ILoadSchedule.from_sets(("weight_lb", "headwind_kt"), (WEIGHTS, WINDS), sets)


def test_nodes_give_their_own_sets_exactly(schedule):
    for w, h in itertools.product(WEIGHTS, WINDS):
        got = schedule.iloads_at({"weight_lb": w, "headwind_kt": h})
        assert got.tolist() == _set(w, h).to_vector().tolist()


def test_interpolation_in_band_is_linear_along_each_variable(schedule):
    i_v, i_x = NAMES.index("v_land_keas"), NAMES.index("x_aim_ft")
    mid = schedule.iloads_at({"weight_lb": 207_500.0, "headwind_kt": -1.25})
    assert mid[i_v] == pytest.approx(192.5)  # halfway 190 -> 195
    assert mid[i_x] == pytest.approx(1000.0 - 50.0)  # halfway 600 -> 1300
    quarter = schedule.iloads_at({"weight_lb": 230_000.0, "headwind_kt": 7.5 + 17.5 / 4})
    assert quarter[i_x] == pytest.approx(1300.0 + 700.0 / 4)
    # the i-loads that do not vary over the grid stay at the nominal value
    nominal = ILoads.nominal().to_vector()
    same = [j for j in range(len(NAMES)) if j not in (i_v, i_x)]
    assert np.allclose(mid[same], nominal[same], rtol=0, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    w=st.floats(200_000.0, 230_000.0, allow_nan=False),
    h=st.floats(-10.0, 25.0, allow_nan=False),
)
def test_in_band_values_stay_within_the_cell_corners_and_one_cell_holds_the_day(schedule, w, h):
    known = {"weight_lb": w, "headwind_kt": h}
    x = schedule.iloads_at(known)
    holding = [c for c in schedule.cells() if c.contains(known)]
    assert len(holding) == 1
    cell = holding[0]
    assert schedule.cell_of(known) == cell
    corners = np.array(
        [
            _set(a, b).to_vector()
            for a, b in itertools.product(cell.bounds["weight_lb"], cell.bounds["headwind_kt"])
        ]
    )
    assert np.all(x >= corners.min(axis=0) - 1e-9) and np.all(x <= corners.max(axis=0) + 1e-9)
    ILoads.from_vector(x)  # an interpolated set is inside the i-load box


@pytest.mark.parametrize(
    ("known", "named"),
    [
        ({"weight_lb": 199_999.0, "headwind_kt": 0.0}, "weight_lb=199999 lb"),
        ({"weight_lb": 215_000.0, "headwind_kt": 25.5}, "headwind_kt=25.5 kt"),
        ({"weight_lb": 215_000.0, "headwind_kt": float("nan")}, "headwind_kt=nan"),
    ],
)
def test_outside_its_range_it_refuses(schedule, known, named):
    with pytest.raises(OutsideScheduleError, match=named.replace(".", r"\.")) as info:
        schedule.iloads_at(known)
    assert "outside the schedule's range" in str(info.value)
    assert schedule.cell_of(known) is None


def test_the_file_form_round_trips(schedule, tmp_path):
    text = schedule.to_toml()
    back = ILoadSchedule.from_mapping(tomllib.loads(text)["schedule"])
    assert back == schedule
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert ILoadSchedule.from_file(path) == schedule
    assert len(schedule.cells()) == 4
    assert schedule.range() == {"weight_lb": (200_000.0, 230_000.0), "headwind_kt": (-10.0, 25.0)}


def _table(schedule: ILoadSchedule) -> dict:
    return tomllib.loads(schedule.to_toml())["schedule"]


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda t: t.update(variables=["weight_lb", "crosswind_kt"]), "crosswind_kt"),
        (lambda t: t.update(variables=["weight_lb", "weight_lb"]), "schedule.variables"),
        (lambda t: t.update(weight_lb=[215_000.0, 200_000.0, 230_000.0]), "schedule.weight_lb"),
        (lambda t: t.update(headwind_kt=[0.0]), "schedule.headwind_kt"),
        (lambda t: t.update(colour="red"), "unknown keys ['colour']"),
        (lambda t: t["node"].pop(), "no i-load set at"),
        (lambda t: t["node"][0].update(weight_lb=201_000.0), "schedule.node[0].weight_lb"),
        (lambda t: t["node"][1]["iloads"].pop("sigma_ft"), "schedule.node[1].iloads: missing"),
        (lambda t: t["node"][2]["iloads"].update(v_land_keas=250.0), "schedule.node[2]"),
        (lambda t: t["node"][3]["iloads"].update(x_aim_ft="far"), "schedule.node[3].iloads"),
        (lambda t: t["node"].append(dict(t["node"][0])), "a second set"),
    ],
)
def test_bad_input_is_one_line_naming_the_field(schedule, edit, field):
    table = _table(schedule)
    edit(table)
    with pytest.raises(ConfigError) as info:
        ILoadSchedule.from_mapping(table)
    message = str(info.value)
    assert field in message and "\n" not in message


def test_a_range_error_names_the_node_and_the_iload(schedule):
    table = _table(schedule)
    table["node"][4]["iloads"]["v_land_keas"] = 250.0
    with pytest.raises(ConfigError, match=r"v_land_keas = 250 KEAS is out of range"):
        ILoadSchedule.from_mapping(table)


def test_bad_files_are_named(tmp_path):
    with pytest.raises(ConfigError, match="cannot read schedule file"):
        ILoadSchedule.from_file(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("[schedule\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        ILoadSchedule.from_file(tmp_path / "bad.toml")
    (tmp_path / "empty.toml").write_text("x = 1\n")
    with pytest.raises(ConfigError, match=r"no \[schedule\] table"):
        ILoadSchedule.from_file(tmp_path / "empty.toml")


def test_one_variable_schedule_by_weight():
    sets = {(w,): _set(w, 0.0) for w in (200_000.0, 230_000.0)}
    s = ILoadSchedule.from_sets(("weight_lb",), ((200_000.0, 230_000.0),), sets)
    got = s.iloads_at({"weight_lb": 215_000.0, "headwind_kt": 99.0})  # headwind not read
    assert got[NAMES.index("v_land_keas")] == pytest.approx(195.0)
