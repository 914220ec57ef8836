"""Generate ``hv.xml`` (the autoland-sbo orbiter-class glider) from the public data tables.

Run ``python scripts/make_hv.py`` to rewrite ``aircraft/hv/hv.xml`` from the template
``aircraft/hv/hv.xml.in``. A build tool (``aircraft/`` holds data only): nothing imports it at
run time.

Sources (tags as in ``docs/vehicle-data.md`` §0, where the raw numbers are tabulated): S1 JSBSim Shuttle.xml,
S2/S3 FlightGear SpaceShuttle, S4 Space Shuttle Ultra ADDB-style tables (``SSU_Aero.csv`` etc.),
S5 Sokolov thesis, S7 NASA Shuttle Reference Manual.  The raw numbers below are those of the
data sheet; the smoothing (least-squares polynomials in alpha, Mach interpolation) is ours.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent.parent / "aircraft" / "hv"

GEAR_DEPLOY_TIME_S = 3.0  # SSU ~3.3 s, FG 1.5 s (vehicle-data 4)
SPEEDBRAKE_RATE_DPS = 10.8  # 0 -> 87.2 deg in 8.08 s (S3)
ELEVON_RATE_DPS = 20.0  # ~20 deg/s (S2 derived, vehicle-data 4)
CL_FLIGHT_FACTOR = 1.10  # flight-derived subsonic lift correction (S3), see basic_tables()

ALPHA = np.array([-5, -2.5, 0, 2.5, 5, 7.5, 10, 12.5, 15, 17.5, 20, 22.5, 25.0])
MACH = np.array([0.2, 0.25, 0.4, 0.6, 0.8, 0.9, 0.95])

# --- S4 SSU_Aero.csv basic airframe (vehicle-data.md 2.1), alpha 0..25 ---------------------
A_DATA = np.array([0, 2.5, 5, 7.5, 10, 12.5, 15, 20, 25.0])
CL_DATA = {
    0.25: [-0.040, 0.071, 0.183, 0.306, 0.413, 0.524, 0.644, 0.925, 1.097],
    0.6: [-0.045, 0.082, 0.189, 0.316, 0.428, 0.558, 0.683, 0.937, 1.053],
    0.9: [-0.050, 0.081, 0.214, 0.336, 0.458, 0.579, 0.694, 0.904, 0.946],
}
CD_DATA = {
    0.25: [0.0587, 0.0588, 0.0630, 0.0739, 0.0900, 0.1159, 0.1532, 0.284, 0.452],
    0.6: [0.0621, 0.0624, 0.0661, 0.0784, 0.0962, 0.1292, 0.1842, 0.352, 0.502],
    0.9: [0.0855, 0.0886, 0.1020, 0.1240, 0.1583, 0.2092, 0.2679, 0.419, 0.542],
}
CM_DATA = {
    0.25: [0.0183, 0.0173, 0.0163, 0.0143, 0.0133, 0.0133, 0.0143, 0.0043, 0.0003],
    0.6: [0.0249, 0.0230, 0.0211, 0.0173, 0.0139, 0.0147, 0.0100, -0.0094, 0.0292],
    0.9: [0.0298, 0.0179, 0.0144, 0.0113, 0.0057, -0.0004, -0.0090, -0.0069, 0.0891],
}


def _mach_blend(values: dict[float, np.ndarray], transonic_factor: float = 1.0) -> np.ndarray:
    """Columns on MACH from rows at M 0.25/0.6/0.9 (M 0.2 = 0.25; M 0.95 = 0.9 x factor)."""
    ms = np.array(sorted(values))
    stack = np.array([values[m] for m in ms])
    cols = []
    for m in MACH:
        if m <= ms[0]:
            cols.append(stack[0])
        elif m >= ms[-1]:
            cols.append(stack[-1] * (transonic_factor if m > ms[-1] else 1.0))
        else:
            cols.append(np.array([np.interp(m, ms, stack[:, j]) for j in range(stack.shape[1])]))
    return np.array(cols).T  # rows x MACH


def _fit(alpha_data, y, deg, alpha_eval, fit_max=25.0):
    a = np.asarray(alpha_data, float)
    y = np.asarray(y, float)
    keep = a <= fit_max
    p = np.polyfit(a[keep], y[keep], deg)
    return np.polyval(p, alpha_eval)


def basic_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # Flight-derived correction (S3 comment, vehicle-data 2.1): preflight data under-predicted
    # subsonic lift/L/D by ~10 %, so CL is scaled by 1.10 below M 0.8 (M 0.25/0.6 rows; the
    # M 0.9 row is left as tabulated, Mach interpolation fades the factor out).  Added by the
    # ALIP lead: without it the vehicle cannot fly the Shuttle's 300 KEAS -> 195 KEAS profile.
    cl = {
        m: _fit(A_DATA, v, 3, ALPHA) * (CL_FLIGHT_FACTOR if m < 0.8 else 1.0)
        for m, v in CL_DATA.items()
    }
    # CD as a smooth function of alpha: quartic fit; beyond the data (alpha < 0) mirror the
    # polar about the zero-lift angle (about 1 deg) so that drag rises again at negative lift.
    cd = {}
    for m, v in CD_DATA.items():
        a0 = 1.0
        a_eval = np.where(ALPHA < a0, 2 * a0 - ALPHA, ALPHA)
        cd[m] = _fit(A_DATA, v, 4, a_eval)
    # Cm: quadratic fit over alpha 0..20 (the alpha 25 points and single spikes are the
    # outliers flagged in vehicle-data.md section 8).
    cm = {m: _fit(A_DATA, v, 2, ALPHA, fit_max=20.0) for m, v in CM_DATA.items()}
    return _mach_blend(cl), _mach_blend(cd, 1.12), _mach_blend(cm)


# --- S4 SSU_Elevon.csv (vehicle-data.md 2.5) -------------------------------------------------
ELEVON = np.array([-40, -30, -20, -10, -5, 0, 5, 10, 15, 20.0])
DCL_E = [-0.389, -0.383, -0.353, -0.198, -0.098, 0.0, 0.088, 0.184, 0.275, 0.369]
DCD_E = [0.050, 0.028, 0.005, -0.009, -0.007, 0.0, 0.009, 0.023, 0.042, 0.070]
DCM_E = {
    0.25: [0.161, 0.165, 0.161, 0.094, 0.045, 0.0, -0.045, -0.090, -0.136, -0.180],
    0.6: [0.160, 0.160, 0.154, 0.096, 0.049, 0.0, -0.047, -0.102, -0.153, -0.204],
    0.9: [0.142, 0.124, 0.100, 0.063, 0.038, 0.0, -0.050, -0.113, -0.164, -0.208],
}

# --- S4 speedbrake increments (vehicle-data.md 2.3), rel. to closed ----------------------------
SB = np.array([0, 15, 25, 40, 55, 70, 87.2])
DCD_SB = {
    0.25: [0, 0.0019, 0.0060, 0.0129, 0.0209, 0.0319, 0.0460],
    0.6: [0, 0.0024, 0.0052, 0.0153, 0.0250, 0.0353, 0.0429],
    0.9: [0, 0.0003, 0.0037, 0.0163, 0.0274, 0.0364, 0.0464],
}
DCM_SB = {
    0.25: [0, 0.0047, 0.0097, 0.0173, 0.0280, 0.0404, 0.0517],
    0.6: [0, 0.0036, 0.0066, 0.0197, 0.0320, 0.0416, 0.0509],
    0.9: [0, 0.0024, 0.0081, 0.0200, 0.0345, 0.0481, 0.0641],
}
DCL_SB = [0, -0.004, -0.008, -0.017, -0.026, -0.037, -0.050]

# --- ADDB DCDLG/DCLLG as tabulated in S3 (vehicle-data.md 2.4) ---------------------------------
GEAR_A = [-10, 0, 5, 10, 15, 20, 25.0]
GEAR_DCD = [0.0273, 0.0230, 0.0210, 0.0200, 0.0200, 0.0190, 0.0183]
GEAR_DCL = [0.017, 0.0058, 0.0019, -0.0013, -0.0045, -0.0074, -0.0084]

# --- S4 SSU_GroundEffect.csv, delta-e 0 (vehicle-data.md 2.8) ----------------------------------
HB = np.array([0.025, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 1.5])
GE_ALPHA = np.array([-5, 0, 4, 8, 12, 16, 20, 25.0])
GE_CL8 = np.array([0.157, 0.135, 0.095, 0.040, 0.022, 0.011, 0.0, 0.0])
GE_CL12 = np.array([0.250, 0.205, 0.137, 0.064, 0.044, 0.026, 0.002, 0.0])
GE_CD8 = np.array([0.020, 0.019, 0.016, 0.010, 0.006, 0.000, -0.001, 0.0])
GE_CM8 = np.array([0.043, 0.033, 0.022, 0.011, 0.007, 0.004, 0.002, 0.0])
GE_CM12 = np.array([-0.029, -0.017, -0.007, -0.004, -0.002, 0.0, 0.0, 0.0])

# --- S4 body flap (vehicle-data.md 2.6) ---------------------------------------------------------
BF = np.array([-11.7, -5, 0, 5, 10, 16.3, 22.5])
DCL_BF = [-0.032, -0.014, 0, 0.014, 0.028, 0.045, 0.077]
DCD_BF = [0.0024, 0.0002, 0, 0.0008, 0.0027, 0.0074, 0.0150]
DCM_BF = {
    0.25: [0.017, 0.008, 0, -0.009, -0.017, -0.031, -0.045],
    0.6: [0.020, 0.009, 0, -0.010, -0.020, -0.034, -0.049],
    0.9: [0.021, 0.010, 0, -0.013, -0.026, -0.045, -0.065],
}


def ground_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows HB, columns GE_ALPHA. Lift/drag increments scale with (alpha - 1 deg), the
    ADDB shape being an average of the alpha 8 and 12 deg columns; capped at alpha 16 deg."""
    shape_cl = 0.5 * (GE_CL8 / 7.0 + GE_CL12 / 11.0)  # per deg of (alpha - 1)
    k = np.clip(GE_ALPHA, None, 16.0) - 1.0
    dcl = np.outer(shape_cl, k)
    dcd = np.outer(GE_CD8 / 7.0, np.clip(k, 0.0, None))
    w = np.clip((GE_ALPHA - 8.0) / 4.0, 0.0, 1.0)
    dcm = np.outer(GE_CM8, 1 - w) + np.outer(GE_CM12, w)
    return dcl, dcd, dcm


def _fmt_row(vals) -> str:
    return " ".join(f"{v:9.4f}" for v in vals)


def table2(name: str, row_prop: str, col_prop: str, rows, cols, data, comment: str) -> str:
    data = np.asarray(data)
    assert data.shape == (len(rows), len(cols)), (name, data.shape)
    lines = [f"    <!-- {comment} -->", f'    <function name="{name}">', "      <table>"]
    lines.append(f'        <independentVar lookup="row">{row_prop}</independentVar>')
    lines.append(f'        <independentVar lookup="column">{col_prop}</independentVar>')
    lines.append("        <tableData>")
    lines.append("              " + " ".join(f"{c:9.4f}" for c in cols))
    for r, vals in zip(rows, data, strict=True):
        lines.append(f"        {r:6.3f} " + _fmt_row(vals))
    lines += ["        </tableData>", "      </table>", "    </function>"]
    return "\n".join(lines)


def table1(name: str, row_prop: str, rows, data, comment: str) -> str:
    lines = [f"    <!-- {comment} -->", f'    <function name="{name}">', "      <table>"]
    lines.append(f"        <independentVar>{row_prop}</independentVar>")
    lines.append("        <tableData>")
    for r, v in zip(rows, data, strict=True):
        lines.append(f"        {r:7.3f} {v:9.4f}")
    lines += ["        </tableData>", "      </table>", "    </function>"]
    return "\n".join(lines)


def aero_xml() -> str:
    cl, cd, cm = basic_tables()
    out = []
    A, M = "aero/alpha-deg", "velocities/mach"
    out.append(
        table2(
            "aero/data/CL_basic",
            A,
            M,
            ALPHA,
            MACH,
            cl,
            "CL basic (de=0, BF=0, SB closed, gear up). S4 SSU_Aero.csv rotated to wind axes "
            "(vehicle-data 2.1); cubic LSQ fit in alpha per Mach, linear in Mach",
        )
    )
    out.append(
        table2(
            "aero/data/CD_basic",
            A,
            M,
            ALPHA,
            MACH,
            cd,
            "CD basic. S4 (vehicle-data 2.1); quartic LSQ fit in alpha, mirrored about "
            "alpha 1 deg below the data; M 0.95 = M 0.9 x 1.12 (drag rise)",
        )
    )
    out.append(
        table2(
            "aero/data/Cm_basic",
            A,
            M,
            ALPHA,
            MACH,
            cm,
            "Cm basic about AERORP (MRC). S4 (vehicle-data 2.1); quadratic LSQ fit over "
            "alpha 0..20 (alpha 25 spikes dropped, vehicle-data 8)",
        )
    )
    E = "fcs/elevon-pos-deg"
    ncol = len(MACH)
    out.append(
        table2(
            "aero/data/dCL_elevon",
            E,
            M,
            ELEVON,
            MACH,
            np.outer(DCL_E, np.ones(ncol)),
            "Elevon lift increment, S4 SSU_Elevon.csv M 0.25 alpha 5 (vehicle-data 2.5); + = TE down",
        )
    )
    out.append(
        table2(
            "aero/data/dCD_elevon",
            E,
            M,
            ELEVON,
            MACH,
            np.outer(DCD_E, np.ones(ncol)),
            "Elevon drag increment, S4 (vehicle-data 2.5)",
        )
    )
    out.append(
        table2(
            "aero/data/dCm_elevon",
            E,
            M,
            ELEVON,
            MACH,
            _mach_blend(DCM_E),
            "Elevon pitching-moment increment, S4 M 0.25/0.6/0.9 (vehicle-data 2.5)",
        )
    )
    S = "fcs/speedbrake-pos-deg"
    out.append(
        table2(
            "aero/data/dCL_speedbrake",
            S,
            M,
            SB,
            MACH,
            np.outer(DCL_SB, np.ones(ncol)),
            "Speedbrake lift increment, S4 M 0.25 alpha 10 (vehicle-data 2.3)",
        )
    )
    out.append(
        table2(
            "aero/data/dCD_speedbrake",
            S,
            M,
            SB,
            MACH,
            _mach_blend(DCD_SB),
            "Speedbrake drag increment, S4 (vehicle-data 2.3), M 0.25/0.6 at alpha 10, M 0.9 at alpha 5",
        )
    )
    out.append(
        table2(
            "aero/data/dCm_speedbrake",
            S,
            M,
            SB,
            MACH,
            _mach_blend(DCM_SB),
            "Speedbrake pitching-moment increment (nose up), S4 (vehicle-data 2.3)",
        )
    )
    ga = ALPHA
    out.append(
        table1(
            "aero/data/dCL_gear",
            A,
            ga,
            np.interp(ga, GEAR_A, GEAR_DCL),
            "Gear-down lift increment, ADDB DCLLG via S3 (vehicle-data 2.4); x gear/gear-pos-norm",
        )
    )
    out.append(
        table1(
            "aero/data/dCD_gear",
            A,
            ga,
            np.interp(ga, GEAR_A, GEAR_DCD),
            "Gear-down drag increment, ADDB DCDLG via S3 (vehicle-data 2.4); x gear/gear-pos-norm",
        )
    )
    dcl, dcd, dcm = ground_tables()
    H = "aero/h_b-mac-ft"
    out.append(
        table2(
            "aero/data/dCL_ground",
            H,
            A,
            HB,
            GE_ALPHA,
            dcl,
            "Ground-effect lift increment vs h/b, S4 SSU_GroundEffect.csv de=0 (vehicle-data 2.8); "
            "scaled with (alpha-1 deg), capped at alpha 16",
        )
    )
    out.append(
        table2(
            "aero/data/dCD_ground",
            H,
            A,
            HB,
            GE_ALPHA,
            dcd,
            "Ground-effect drag increment (converted row), S4 (vehicle-data 2.8)",
        )
    )
    out.append(
        table2(
            "aero/data/dCm_ground",
            H,
            A,
            HB,
            GE_ALPHA,
            dcm,
            "Ground-effect Cm increment: nose up at alpha 8, nose down at alpha >= 12 (vehicle-data 2.8)",
        )
    )
    B = "fcs/bodyflap-pos-deg"
    out.append(
        table2(
            "aero/data/dCL_bodyflap",
            B,
            M,
            BF,
            MACH,
            np.outer(DCL_BF, np.ones(ncol)),
            "Body-flap lift increment, S4 SSU_BodyFlap.csv M 0.25 alpha 5 (vehicle-data 2.6)",
        )
    )
    out.append(
        table2(
            "aero/data/dCD_bodyflap",
            B,
            M,
            BF,
            MACH,
            np.outer(DCD_BF, np.ones(ncol)),
            "Body-flap drag increment, S4 (vehicle-data 2.6)",
        )
    )
    out.append(
        table2(
            "aero/data/dCm_bodyflap",
            B,
            M,
            BF,
            MACH,
            _mach_blend(DCM_BF),
            "Body-flap Cm increment, S4 (vehicle-data 2.6)",
        )
    )
    return "\n\n".join(out)


def main() -> None:
    template = (HERE / "hv.xml.in").read_text()
    xml = (
        template.replace("@AERO_TABLES@", aero_xml())
        .replace("@GEAR_T@", f"{GEAR_DEPLOY_TIME_S:g}")
        .replace("@SB_RATE@", f"{SPEEDBRAKE_RATE_DPS:g}")
        .replace("@ELEVON_RATE@", f"{ELEVON_RATE_DPS:g}")
    )
    (HERE / "hv.xml").write_text(xml)
    cl, cd, cm = basic_tables()
    ld = cl / cd
    print("L/D max per Mach:", dict(zip(MACH, ld.max(axis=0).round(2), strict=True)))


if __name__ == "__main__":
    main()
