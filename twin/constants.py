"""Vehicle timing and geometry constants, read once from ``aircraft/hv/hv.xml`` (no JSBSim).

The XML is the one source of truth: ALIP can read the same numbers from the FCS properties
``fcs/gear-deploy-time-s`` and ``fcs/speedbrake-rate-dps`` (``<flight_control>`` of hv.xml).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

import aircraft

__all__ = [
    "GEAR_DEPLOY_TIME_S",
    "SPEEDBRAKE_RATE_DPS",
    "FDM_DT_S",
    "CONTROL_EVERY",
    "G_FPS2",
    "RHO0_SLUG_FT3",
    "KT_PER_FPS",
    "ModelGeometry",
    "model_geometry",
]

#: JSBSim integration step, s (100 Hz).
FDM_DT_S = 0.01
#: Flight-software cycle: guidance, DAP, flex and slosh run every CONTROL_EVERY FDM steps (25 Hz).
CONTROL_EVERY = 4
G_FPS2 = 32.174049
RHO0_SLUG_FT3 = 0.0023768924
KT_PER_FPS = 0.5924838


class ModelGeometry:
    """Numbers of a JSBSim model XML the twin needs (structural frame, inches)."""

    def __init__(self, path: Path) -> None:
        root = ET.parse(path).getroot()
        props = {(p.text or "").strip(): float(p.get("value", "0")) for p in root.iter("property")}
        self.gear_deploy_time_s = props["fcs/gear-deploy-time-s"]
        self.speedbrake_rate_dps = props["fcs/speedbrake-rate-dps"]
        mb = root.find("mass_balance")
        assert mb is not None
        w = float(mb.findtext("emptywt", "0"))
        wx = w * float(mb.find("location").findtext("x"))  # type: ignore[union-attr]
        wz = w * float(mb.find("location").findtext("z"))  # type: ignore[union-attr]
        for pm in mb.findall("pointmass"):
            pw = float(pm.findtext("weight", "0"))
            w += pw
            wx += pw * float(pm.find("location").findtext("x"))  # type: ignore[union-attr]
            wz += pw * float(pm.find("location").findtext("z"))  # type: ignore[union-attr]
        self.weight_lb = w
        self.cg_x_in = wx / w
        self.cg_z_in = wz / w
        contacts = {c.get("name"): c for c in root.iter("contact")}
        main = contacts["LEFT_MAIN_GEAR"].find("location")
        nose = contacts["NOSE_GEAR"].find("location")
        self.main_gear_x_in = float(main.findtext("x"))  # type: ignore[union-attr]
        self.main_gear_z_in = float(main.findtext("z"))  # type: ignore[union-attr]
        self.nose_gear_x_in = float(nose.findtext("x"))  # type: ignore[union-attr]
        self.contact_names = [c.get("name") for c in root.iter("contact")]
        self.contact_types = [c.get("type") for c in root.iter("contact")]
        metrics = root.find("metrics")
        self.wing_area_ft2 = float(metrics.findtext("wingarea"))  # type: ignore[union-attr]
        self.chord_ft = float(metrics.findtext("chord"))  # type: ignore[union-attr]

    def main_gear_offset_ft(self) -> tuple[float, float]:
        """Main-gear contact point relative to the nominal CG: (aft, below), ft."""
        return (
            (self.main_gear_x_in - self.cg_x_in) / 12.0,
            (self.cg_z_in - self.main_gear_z_in) / 12.0,
        )


@lru_cache(maxsize=8)
def model_geometry(name: str = aircraft.DEFAULT_MODEL) -> ModelGeometry:
    """Parsed constants of ``aircraft/<name>/<name>.xml`` (cached)."""
    return ModelGeometry(aircraft.model_path(name))


_hv = model_geometry()
#: Landing-gear deploy time (0 -> 1, linear), s: ``fcs/gear-deploy-time-s`` in hv.xml.
GEAR_DEPLOY_TIME_S: float = _hv.gear_deploy_time_s
#: Speedbrake actuator rate limit, deg/s: ``fcs/speedbrake-rate-dps`` in hv.xml.
SPEEDBRAKE_RATE_DPS: float = _hv.speedbrake_rate_dps
del _hv
