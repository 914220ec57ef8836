"""Vehicle data for ALIP, read from the JSBSim model the twin flies (one source of truth).

:func:`VehicleData.from_model` parses ``aircraft/<name>/<name>.xml``: metrics, mass and the
``aero/data/*`` tables named in docs/INTERFACES.md §1. :mod:`alip.polar` turns them into the
trimmed drag polar ALIP integrates.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

import aircraft

__all__ = ["Table", "VehicleData", "VehicleDataError", "load_vehicle"]

_LENGTH_TO_FT = {"FT": 1.0, "IN": 1.0 / 12.0, "M": 3.280839895}
_AREA_TO_FT2 = {"FT2": 1.0, "M2": 10.76391041671}
_WEIGHT_TO_LB = {"LBS": 1.0, "LB": 1.0, "KG": 2.20462262185}

REQUIRED_TABLES = (
    "CL_basic",
    "CD_basic",
    "Cm_basic",
    "dCL_elevon",
    "dCD_elevon",
    "dCm_elevon",
    "dCL_speedbrake",
    "dCD_speedbrake",
    "dCm_speedbrake",
    "dCL_gear",
    "dCD_gear",
    "dCL_ground",
    "dCD_ground",
    "dCm_ground",
)


class VehicleDataError(ValueError):
    """The model XML lacks something ALIP needs (names the element)."""


@dataclass(frozen=True)
class Table:
    """A JSBSim table: 1-D (``columns`` empty) or 2-D, linear interpolation, clamped ends.

    Attributes
    ----------
    rows, columns : numpy.ndarray
        Breakpoints (row variable, column variable).
    values : numpy.ndarray
        Shape (len(rows),) or (len(rows), len(columns)).
    row_var, column_var : str
        JSBSim property names of the independent variables.
    """

    rows: np.ndarray
    columns: np.ndarray
    values: np.ndarray
    row_var: str
    column_var: str = ""

    def __call__(self, row: np.ndarray, column: np.ndarray | None = None) -> np.ndarray:
        """Bilinear (or linear) interpolation with JSBSim's clamping at the table ends."""
        row = np.asarray(row, dtype=float)
        if self.columns.size == 0:
            return np.interp(row, self.rows, self.values)
        column = np.asarray(column, dtype=float)
        row, column = np.broadcast_arrays(row, column)
        r = np.clip(row, self.rows[0], self.rows[-1])
        c = np.clip(column, self.columns[0], self.columns[-1])
        i = np.clip(np.searchsorted(self.rows, r, side="right") - 1, 0, self.rows.size - 2)
        j = np.clip(np.searchsorted(self.columns, c, side="right") - 1, 0, self.columns.size - 2)
        tr = (r - self.rows[i]) / (self.rows[i + 1] - self.rows[i])
        tc = (c - self.columns[j]) / (self.columns[j + 1] - self.columns[j])
        v = self.values
        return (
            v[i, j] * (1 - tr) * (1 - tc)
            + v[i + 1, j] * tr * (1 - tc)
            + v[i, j + 1] * (1 - tr) * tc
            + v[i + 1, j + 1] * tr * tc
        )


@dataclass(frozen=True, eq=False)
class VehicleData:
    """Mass, geometry and aerodynamic tables of the vehicle, as ALIP needs them.

    Attributes
    ----------
    name : str
        Model name (``aircraft/<name>/<name>.xml``).
    weight_lb : float
        Landing weight, lb.
    wing_area_ft2, span_ft, chord_ft : float
        Reference area, span and mean aerodynamic chord.
    x_cg_in, x_aero_ref_in : float
        Structural-frame x of the CG and of the aerodynamic reference point (AERORP), in.
    mac_height_above_gear_ft : float
        Height of the AERORP above the main-gear contact point at zero pitch (used for h/b).
    gear_deploy_time_s, speedbrake_rate_dps : float
        Gear extension time (s) and speedbrake actuator rate (deg/s), from the FCS properties
        ``fcs/gear-deploy-time-s`` and ``fcs/speedbrake-rate-dps``.
    tables : dict
        ``{"CL_basic": Table, ...}``, see docs/INTERFACES.md §1.
    """

    name: str
    weight_lb: float
    wing_area_ft2: float
    span_ft: float
    chord_ft: float
    x_cg_in: float
    x_aero_ref_in: float
    mac_height_above_gear_ft: float
    tables: dict[str, Table] = field(repr=False)
    gear_deploy_time_s: float = 3.0
    speedbrake_rate_dps: float = 10.0

    @property
    def mass_slug(self) -> float:
        """Mass, slug."""
        return self.weight_lb / 32.174049

    def with_weight(self, weight_lb: float) -> VehicleData:
        """The same vehicle at another weight, lb (must be positive)."""
        if not weight_lb > 0:
            raise ValueError(f"weight_lb must be > 0, got {weight_lb}")
        return dataclasses.replace(self, weight_lb=float(weight_lb))

    @classmethod
    def from_model(
        cls, name: str = aircraft.DEFAULT_MODEL, path: str | Path | None = None
    ) -> VehicleData:
        """Parse the JSBSim model XML (``aircraft/<name>/<name>.xml`` unless ``path`` is given)."""
        path = Path(path) if path is not None else aircraft.model_path(name)
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as exc:
            raise VehicleDataError(f"{path}: not valid XML: {exc}") from None
        metrics = _required(root, "metrics", path)
        area = _quantity(_required(metrics, "wingarea", path), _AREA_TO_FT2, path)
        span = _quantity(_required(metrics, "wingspan", path), _LENGTH_TO_FT, path)
        chord = _quantity(_required(metrics, "chord", path), _LENGTH_TO_FT, path)
        aero_ref = _location(metrics, "AERORP", path)
        mass = _required(root, "mass_balance", path)
        weight = _quantity(_required(mass, "emptywt", path), _WEIGHT_TO_LB, path)
        for pm in mass.findall("pointmass"):
            weight += _quantity(_required(pm, "weight", path), _WEIGHT_TO_LB, path)
        cg = _location(mass, "CG", path)
        gear_z = _main_gear_z_in(root)
        mac_height = (aero_ref[2] - gear_z) / 12.0 if gear_z is not None else 10.0
        tables = _aero_tables(root, path)
        fcs_props = _declared_properties(root.find("flight_control"))
        return cls(
            gear_deploy_time_s=fcs_props.get("fcs/gear-deploy-time-s", 3.0),
            speedbrake_rate_dps=fcs_props.get("fcs/speedbrake-rate-dps", 10.0),
            name=path.stem,
            weight_lb=weight,
            wing_area_ft2=area,
            span_ft=span,
            chord_ft=chord,
            x_cg_in=cg[0],
            x_aero_ref_in=aero_ref[0],
            mac_height_above_gear_ft=mac_height,
            tables=tables,
        )


@lru_cache(maxsize=4)
def load_vehicle(name: str = aircraft.DEFAULT_MODEL) -> VehicleData:
    """Cached :meth:`VehicleData.from_model` for a model shipped in ``aircraft/``."""
    return VehicleData.from_model(name)


# ---------------------------------------------------------------------------- XML helpers
def _required(parent: ET.Element, tag: str, path: Path) -> ET.Element:
    el = parent.find(tag)
    if el is None:
        raise VehicleDataError(f"{path}: missing <{tag}> in <{parent.tag}>")
    return el


def _quantity(el: ET.Element, units: dict[str, float], path: Path) -> float:
    unit = el.get("unit", next(iter(units))).upper()
    if unit not in units:
        raise VehicleDataError(f"{path}: <{el.tag}> unit {unit!r} not one of {sorted(units)}")
    try:
        return float((el.text or "").strip()) * units[unit]
    except ValueError:
        raise VehicleDataError(f"{path}: <{el.tag}> is not a number: {el.text!r}") from None


def _location(parent: ET.Element, name: str, path: Path) -> tuple[float, float, float]:
    for loc in parent.findall("location"):
        if loc.get("name") == name:
            scale = _LENGTH_TO_FT[loc.get("unit", "IN").upper()] * 12.0
            return tuple(float(loc.find(a).text) * scale for a in ("x", "y", "z"))  # type: ignore[return-value]
    raise VehicleDataError(f'{path}: missing <location name="{name}"> in <{parent.tag}>')


def _declared_properties(parent: ET.Element | None) -> dict[str, float]:
    """``<property value="...">name</property>`` declarations directly inside ``parent``."""
    out: dict[str, float] = {}
    if parent is None:
        return out
    for prop in parent.findall("property"):
        if prop.get("value") is not None and prop.text:
            try:
                out[prop.text.strip()] = float(prop.get("value"))
            except ValueError:
                continue
    return out


def _main_gear_z_in(root: ET.Element) -> float | None:
    """Structural z (in) of the lowest BOGEY contact aft of the nose (main gear), if any."""
    zs = []
    for contact in root.iter("contact"):
        if contact.get("type", "").upper() != "BOGEY":
            continue
        loc = contact.find("location")
        if loc is None:
            continue
        scale = _LENGTH_TO_FT[loc.get("unit", "IN").upper()] * 12.0
        zs.append((float(loc.find("x").text) * scale, float(loc.find("z").text) * scale))
    if not zs:
        return None
    aft_x = max(x for x, _ in zs)
    return min(z for x, z in zs if abs(x - aft_x) < 60.0)


def _aero_tables(root: ET.Element, path: Path) -> dict[str, Table]:
    aero = _required(root, "aerodynamics", path)
    found: dict[str, Table] = {}
    for fn in aero.iter("function"):
        name = fn.get("name", "")
        if not name.startswith("aero/data/"):
            continue
        table = fn.find(".//table")
        if table is None:
            raise VehicleDataError(f"{path}: function {name} holds no <table>")
        found[name.removeprefix("aero/data/")] = _parse_table(table, name, path)
    missing = [t for t in REQUIRED_TABLES if t not in found]
    if missing:
        raise VehicleDataError(
            f"{path}: missing aero data function(s) {', '.join('aero/data/' + m for m in missing)}"
        )
    return found


def _parse_table(table: ET.Element, name: str, path: Path) -> Table:
    ivars = table.findall("independentVar")
    data_el = table.find("tableData")
    if not ivars or data_el is None:
        raise VehicleDataError(f"{path}: table of {name} needs <independentVar> and <tableData>")
    row_var = (ivars[0].text or "").strip()
    lines = [ln.split() for ln in (data_el.text or "").strip().splitlines() if ln.strip()]
    try:
        if len(ivars) == 1:
            arr = np.array([[float(v) for v in ln] for ln in lines])
            return Table(arr[:, 0], np.empty(0), arr[:, 1], row_var)
        columns = np.array([float(v) for v in lines[0]])
        body = np.array([[float(v) for v in ln] for ln in lines[1:]])
    except (ValueError, IndexError):
        raise VehicleDataError(f"{path}: table of {name} has malformed <tableData>") from None
    if body.shape[1] != columns.size + 1:
        raise VehicleDataError(f"{path}: table of {name}: rows do not match {columns.size} columns")
    return Table(body[:, 0], columns, body[:, 1:], row_var, (ivars[1].text or "").strip())
