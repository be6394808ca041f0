"""Builder of the HPA-class airframe tables: ``python -m lucontrol_env.data.build_tables``.

The 1991-92 Controls Design Challenge tables are not public, so the aerodynamic and propulsion
tables are built here from the published facts (weight, wing area, span, chord, thrust, limits;
DESIGN.md) and documented semi-empirical methods. Every constant is a field of
``Design``, either a published figure or a stated
engineering assumption, with its source in ``SOURCES``; the manifest repeats both. Nothing is
fitted to a controller.

Aerodynamics (per lifting surface, wing-body ``wb`` and horizontal tail ``h``):

* lift slope ``a(M)``: DATCOM / Helmbold-Diederich subsonic formula with Prandtl-Glauert
  ``beta = sqrt(1 - M^2)`` (Raymer Ch. 12), ``a = 2 pi A F_b / (2 + sqrt(4 + A^2 beta^2 / eta^2
  (1 + tan^2(Lambda_t) / beta^2)))``; supersonic linear theory ``4 / sqrt(M^2 - 1)`` with the
  Mach-cone tip loss ``(1 - 1 / (2 A sqrt(M^2 - 1)))``; smoothstep blend for 1.0 <= M <= 1.4;
* separation (Kirchhoff-type) fraction ``f(alpha) = 1 / (1 + exp((|alpha| - alpha_s) / w))``
  blends attached flow with the flat plate (normal-force coefficient ``C_D90``):
  ``CL = f a sin(alpha) cos(alpha) + (1 - f) C_D90 sin(alpha) cos(alpha)``,
  ``CD_lift = f K(M) CL_att^2 + (1 - f) C_D90 sin^2(alpha)``;
* induced-drag factor with leading-edge suction ``S(M)`` (Raymer Ch. 12):
  ``K = S / (pi e A) + (1 - S) / a(M)``, ``S`` falling to zero once the leading edge is
  supersonic (``M >= 1 / cos(Lambda_LE)``), so ``K -> 1 / a`` supersonically;
* zero-lift drag: equivalent skin friction ``C_fe S_wet / S`` (Raymer Ch. 12) plus wave drag,
  Sears-Haack with the empirical factor ``E_WD`` and the sweep correction (Raymer Ch. 12),
  faired through transonic by Raymer's rules (zero at M_cr, +0.002 at M_DD, half the M 1.05 value
  at M 1.0);
* tail angle ``alpha_h = alpha - eps + delta_H`` with downwash ``eps = 2 CL_wb / (pi A)``
  (lifting line, Nelson Ch. 2); tail forces scaled by ``eta_h S_h / S``;
* ``Cm = CN_wb (x_cg - x_cp) - eta_h V_H CN_h`` about the CG (chord units from the MAC leading
  edge); the wing-body aerodynamic centre moves aft supersonically and the centre of pressure
  moves to mid-chord when the flow separates; ``V_H = S_h l_h / (S c)``;
* pitch damping ``Cmq + Cm_alpha_dot`` over Mach, lumped in one table: the tail's pitch-rate
  term ``-2 eta_h V_H (l_h / c) a_h(M)`` and its downwash-lag term, the same times
  ``d eps / d alpha``, each plus 10 % for wing and body (DATCOM form; ``pitch_damping_parts``).

Thrust: two engines, the published F100-PW-200 installed-thrust deck scaled to the paper's
2 x 34,000 lbf, continued above Mach 1.0 by Mattingly's lapse shape and above 50,000 ft by the J79
deck's low-pressure loss (``lucontrol_env.data.thrust_model``); linear in power-lever angle
idle -> military (20 -> 87 deg) and military -> maximum (87 -> 135 deg).
"""

from __future__ import annotations

import argparse
import hashlib
import json
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import PchipInterpolator

from lucontrol_env.data.airframe_design import DESIGN, REFERENCES, SOURCES, Design
from lucontrol_env.data.thrust_model import thrust_table
from lucontrol_env.io import atomic_write_files

DATA_DIR = Path(__file__).resolve().parent
TABLES_NAME = "airframe_tables.npz"
MANIFEST_NAME = "airframe_manifest.json"
_DEG = np.pi / 180.0


ALPHA_DEG = np.concatenate(
    [np.arange(-30.0, -10.0, 5.0), np.arange(-10.0, 40.0, 1.0), np.arange(40.0, 90.1, 5.0)]
)
MACH = np.array(
    [0.0, 0.2, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.3, 1.4]
    + [1.6, 1.8, 2.0, 2.2, 2.4, 2.5]
)
STABILATOR_DEG = np.arange(-25.0, 15.1, 2.5)
CMQ_MACH = MACH.copy()
THROTTLE_DEG = np.array([20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 87.0, 95.0, 105.0, 115.0])
THROTTLE_DEG = np.concatenate([THROTTLE_DEG, [125.0, 135.0]])
THRUST_ALTITUDE_FT = np.arange(0.0, 80_001.0, 5_000.0)
THRUST_MACH = np.round(np.arange(0.0, 2.501, 0.1), 10)


def smoothstep(x: np.ndarray | float, x0: float, x1: float) -> np.ndarray:
    """Cubic smoothstep: 0 below x0, 1 above x1, ``3 s^2 - 2 s^3`` between (C1-continuous)."""
    s = np.clip((np.asarray(x, dtype=float) - x0) / (x1 - x0), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def sweep_at(sweep_le_rad: float, aspect: float, taper: float, chord_fraction: float) -> float:
    """Sweep of the constant-chord-fraction line of a trapezoidal wing (rad).

    ``tan L_x = tan L_LE - (4 / A) x (1 - lambda) / (1 + lambda)``.
    """
    t = np.tan(sweep_le_rad) - 4.0 / aspect * chord_fraction * (1.0 - taper) / (1.0 + taper)
    return float(np.arctan(t))


def lift_slope_per_rad(
    mach: np.ndarray, aspect: float, sweep_le_deg: float, taper: float, factor: float, eta: float
) -> np.ndarray:
    """Lift-curve slope ``a(M)`` per rad, subsonic DATCOM formula blended to linear theory.

    Args:
        mach: Mach numbers.
        aspect: Aspect ratio A.
        sweep_le_deg: Leading-edge sweep, deg.
        taper: Taper ratio.
        factor: Body factor ``F S_exp / S_ref``.
        eta: Section lift-slope efficiency ``cl_alpha / (2 pi)``.
    """
    tan_t = np.tan(sweep_at(sweep_le_deg * _DEG, aspect, taper, 0.4))  # max-thickness line
    m_sub = np.minimum(mach, 1.0)
    beta2 = 1.0 - m_sub**2
    root = np.sqrt(4.0 + aspect**2 / eta**2 * (beta2 + tan_t**2))
    a_sub = 2.0 * np.pi * aspect * factor / (2.0 + root)
    m_sup = np.maximum(mach, 1.4)
    beta = np.sqrt(m_sup**2 - 1.0)
    a_sup = 4.0 / beta * (1.0 - 1.0 / (2.0 * aspect * beta)) * factor
    w = smoothstep(mach, 1.0, 1.4)
    return (1.0 - w) * a_sub + w * a_sup


def surface_coefficients(
    alpha_rad: np.ndarray,
    a_per_rad: np.ndarray,
    k_induced: np.ndarray,
    alpha_stall_deg: float,
    width_deg: float,
    cd90: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Lift, lift-dependent drag, normal force and separation fraction of one surface.

    Returns:
        ``(CL, CD_lift, CN, f)`` with ``f`` the attached fraction (1 attached, 0 separated).
    """
    f = 1.0 / (1.0 + np.exp((np.abs(alpha_rad) - alpha_stall_deg * _DEG) / (width_deg * _DEG)))
    sc = np.sin(alpha_rad) * np.cos(alpha_rad)
    cl_att = a_per_rad * sc
    cl = f * cl_att + (1.0 - f) * cd90 * sc
    cd = f * k_induced * cl_att**2 + (1.0 - f) * cd90 * np.sin(alpha_rad) ** 2
    cn = cl * np.cos(alpha_rad) + cd * np.sin(alpha_rad)
    return cl, cd, cn, f


def induced_drag_factor(mach: np.ndarray, a_per_rad: np.ndarray, d: Design) -> np.ndarray:
    """``K(M) = S / (pi e A) + (1 - S) / a(M)``, suction S lost as the leading edge goes sonic."""
    aspect = d.span_ft**2 / d.wing_area_ft2
    m_le = 1.0 / np.cos(d.wing_sweep_le_deg * _DEG)
    s = d.leading_edge_suction * (1.0 - smoothstep(mach, 1.0, m_le))
    return s / (np.pi * d.oswald_suction_efficiency * aspect) + (1.0 - s) / a_per_rad


def zero_lift_drag(mach: np.ndarray, d: Design) -> np.ndarray:
    """``CD0(M)``: friction plus stores plus faired wave drag (Raymer Ch. 12)."""
    cd_friction = d.skin_friction_cfe * d.wetted_area_ft2 / d.wing_area_ft2 + d.stores_cd0
    sears_haack = 4.5 * np.pi * (d.max_area_ft2 / d.length_ft) ** 2
    sweep_term = 1.0 - np.pi * d.wing_sweep_le_deg**0.77 / 100.0

    def wave(m: np.ndarray) -> np.ndarray:
        m = np.maximum(m, 1.2)
        return d.wave_drag_ewd * (1.0 - 0.386 * (m - 1.2) ** 0.57 * sweep_term) * sears_haack

    cd_w12 = float(wave(np.array(1.2)) / d.wing_area_ft2)
    m_dd = d.mach_drag_divergence
    knots_m = np.array([0.0, m_dd - 0.08, m_dd, 1.0, 1.05, 1.2])
    knots_cd = np.array([0.0, 0.0, 0.002, 0.5 * cd_w12, cd_w12, cd_w12])
    transonic = PchipInterpolator(knots_m, knots_cd, extrapolate=True)
    mach = np.asarray(mach, dtype=float)
    cd_wave = np.where(mach <= 1.2, transonic(np.minimum(mach, 1.2)), wave(mach) / d.wing_area_ft2)
    return cd_friction + np.where(mach <= m_dd - 0.08, 0.0, cd_wave)


def aerodynamic_centre_mac(mach: np.ndarray, d: Design) -> np.ndarray:
    """Wing-body aerodynamic centre, fraction of MAC aft of its leading edge."""
    return d.ac_subsonic_mac + (d.ac_supersonic_mac - d.ac_subsonic_mac) * smoothstep(
        mach, 0.9, 1.4
    )


def surface_parameters(mach: np.ndarray, d: Design) -> dict[str, Any]:
    """Mach-dependent parameters of the wing-body and tail (arrays over ``mach``)."""
    aspect = d.span_ft**2 / d.wing_area_ft2
    eta = d.section_efficiency
    a_wb = lift_slope_per_rad(
        mach, aspect, d.wing_sweep_le_deg, d.wing_taper, d.body_lift_factor, eta
    )
    a_h = lift_slope_per_rad(mach, d.tail_aspect, d.tail_sweep_le_deg, d.tail_taper, 1.0, eta)
    return {
        "aspect": aspect,
        "a_wb": a_wb,
        "a_h": a_h,
        "k_wb": induced_drag_factor(mach, a_wb, d),
        "cd0": zero_lift_drag(mach, d),
        "x_ac": aerodynamic_centre_mac(mach, d),
        "tail_volume": d.tail_area_ft2 * d.tail_arm_ft / (d.wing_area_ft2 * d.mac_ft),
    }


def centre_of_gravity_mac(d: Design = DESIGN) -> float:
    """CG (fraction of MAC) giving the design static margin at Mach 0.5 in attached flow.

    Neutral point ``x_np = [a_wb x_ac + eta V_H a_h (1 - d eps / d alpha)] / (a_wb + eta S_h/S
    a_h (1 - d eps / d alpha))`` with ``d eps / d alpha = 2 a_wb / (pi A)``.
    """
    p = surface_parameters(np.array([0.5]), d)
    a_wb, a_h, x_ac = float(p["a_wb"][0]), float(p["a_h"][0]), float(p["x_ac"][0])
    deda = 2.0 * a_wb / (np.pi * p["aspect"])
    tail_lift = d.tail_efficiency * d.tail_area_ft2 / d.wing_area_ft2 * a_h * (1.0 - deda)
    tail_moment = d.tail_efficiency * p["tail_volume"] * a_h * (1.0 - deda)
    x_np = (a_wb * x_ac + tail_moment) / (a_wb + tail_lift)
    return float(x_np - d.static_margin_subsonic)


def downwash_gradient(a_wb_per_rad: np.ndarray, aspect: float) -> np.ndarray:
    """``d eps / d alpha = 2 a_wb / (pi A)``: the lifting-line downwash of the tables' tail angle."""
    return 2.0 * a_wb_per_rad / (np.pi * aspect)


def pitch_damping_parts(p: dict[str, Any], d: Design) -> dict[str, np.ndarray]:
    """Pitch-rate and downwash-lag damping over Mach, per rad of ``q c / (2 V)`` (DATCOM form).

    Horizontal tail (DATCOM Sec. 7.4 / Nelson Ch. 3, Roskam Part VI):
    ``Cmq_h = -2 eta V_H (l_h / c) a_h`` and ``Cm_alpha_dot_h = Cmq_h (d eps / d alpha)``: the
    tail sees the downwash the wing shed ``l_h / V`` earlier. The wing-body parts of both are taken
    as 10 % of the tail's (``wing_body_damping_fraction``). The tables lump the two,
    ``Cmq + Cm_alpha_dot``, into the single damping table the paper's Eq. 18 multiplies by
    ``q c / (2 V)``: exact for the short-period mode when ``alpha_dot ~ q`` (level flight, small
    flight-path rate), the usual lumping of tabular models.
    """
    cmq_tail = -2.0 * d.tail_efficiency * p["tail_volume"] * d.tail_arm_ft / d.mac_ft * p["a_h"]
    factor = 1.0 + d.wing_body_damping_fraction
    cmq = factor * cmq_tail
    cm_alpha_dot = factor * cmq_tail * downwash_gradient(p["a_wb"], p["aspect"])
    return {"cmq_per_rad": cmq, "cm_alpha_dot_per_rad": cm_alpha_dot}


def pitch_damping_per_rad(p: dict[str, Any], d: Design) -> np.ndarray:
    """The damping table: ``Cmq + Cm_alpha_dot`` over Mach (``pitch_damping_parts``)."""
    parts = pitch_damping_parts(p, d)
    return parts["cmq_per_rad"] + parts["cm_alpha_dot_per_rad"]


def aero_tables(d: Design) -> dict[str, Any]:
    """``cl, cd, cm`` over (alpha, Mach, stabilator) and ``cmq_per_rad`` over Mach."""
    alpha = ALPHA_DEG[:, None, None] * _DEG
    delta = STABILATOR_DEG[None, None, :] * _DEG
    p = surface_parameters(MACH, d)
    a_wb, a_h, k_wb = (p[k][None, :, None] for k in ("a_wb", "a_h", "k_wb"))
    cd0, x_ac = p["cd0"][None, :, None], p["x_ac"][None, :, None]
    cl_wb, cd_wb, cn_wb, f_wb = surface_coefficients(
        alpha, a_wb, k_wb, d.wing_alpha_stall_deg, d.wing_stall_width_deg, d.flat_plate_cd90
    )
    cn_wb = cn_wb + cd0 * np.sin(alpha)
    downwash = downwash_gradient(cl_wb, p["aspect"])
    alpha_h = alpha - downwash + delta
    cl_h, cd_h, cn_h, _ = surface_coefficients(
        alpha_h, a_h, 1.0 / a_h, d.tail_alpha_stall_deg, d.wing_stall_width_deg, d.tail_cd90
    )
    tail_ratio = d.tail_efficiency * d.tail_area_ft2 / d.wing_area_ft2
    x_cp = f_wb * x_ac + (1.0 - f_wb) * d.cp_separated_mac
    x_cg = centre_of_gravity_mac(d)
    cm = d.cm0 + cn_wb * (x_cg - x_cp) - d.tail_efficiency * p["tail_volume"] * cn_h
    shape = (ALPHA_DEG.size, MACH.size, STABILATOR_DEG.size)
    cmq = pitch_damping_per_rad(p, d)
    return {
        "cl": np.broadcast_to(cl_wb + tail_ratio * cl_h, shape).copy(),
        "cd": np.broadcast_to(cd0 + cd_wb + tail_ratio * cd_h, shape).copy(),
        "cm": np.broadcast_to(cm, shape).copy(),
        "cmq_per_rad": cmq,
    }


def build_arrays(d: Design = DESIGN) -> dict[str, np.ndarray]:
    """All table arrays, keyed as in the npz file."""
    aero = aero_tables(d)
    return {
        "alpha_deg": ALPHA_DEG,
        "mach": MACH,
        "stabilator_deg": STABILATOR_DEG,
        "cl": aero["cl"],
        "cd": aero["cd"],
        "cm": aero["cm"],
        "cmq_mach": CMQ_MACH,
        "cmq_per_rad": aero["cmq_per_rad"],
        "throttle_deg": THROTTLE_DEG,
        "thrust_altitude_ft": THRUST_ALTITUDE_FT,
        "thrust_mach": THRUST_MACH,
        "thrust_lbf": thrust_table(THROTTLE_DEG, THRUST_ALTITUDE_FT, THRUST_MACH, d),
    }


def table_meta(d: Design) -> dict[str, tuple[list[str], str, str]]:
    """Axes, units and provenance of each table (the manifest's ``tables`` entries)."""
    aero_axes = ["alpha_deg", "mach", "stabilator_deg"]
    return {
        "cl": (
            aero_axes,
            "dimensionless, wind axes (perpendicular to V), reference area S",
            "wing-body: DATCOM/Helmbold lift slope with Prandtl-Glauert, linear supersonic theory "
            "4/sqrt(M^2-1) with tip loss, smoothstep blend M 1.0-1.4; Kirchhoff-type separation "
            f"fraction (midpoint {d.wing_alpha_stall_deg:g} deg) blending to the flat plate "
            f"C_D90 = {d.flat_plate_cd90:g}; plus tail lift eta S_h/S CL_h(alpha - eps + delta_H), "
            "downwash eps = 2 CL_wb / (pi A) (lifting line)",
        ),
        "cd": (
            aero_axes,
            "dimensionless, along -V, reference area S",
            "CD0(M): Raymer equivalent skin friction C_fe S_wet/S + stores + Sears-Haack wave drag "
            "with E_WD and sweep correction, faired through transonic by Raymer's rules; "
            "attached lift-dependent drag K(M) CL^2 with K = S/(pi e A) + (1 - S)/CL_alpha and "
            "leading-edge suction S lost once the leading edge is supersonic; separated "
            "C_D90 sin^2(alpha); plus tail drag",
        ),
        "cm": (
            aero_axes,
            "dimensionless, about the CG, reference S c; stabilator positive trailing edge down",
            "CN_wb (x_cg - x_cp) - eta V_H CN_h(alpha - eps + delta_H), V_H = S_h l_h / (S c); "
            f"wing-body aerodynamic centre {d.ac_subsonic_mac:g} -> {d.ac_supersonic_mac:g} MAC "
            f"through M 0.9-1.4, centre of pressure -> {d.cp_separated_mac:g} MAC when "
            f"separated; CG at the Mach 0.5 neutral point less {d.static_margin_subsonic:g} MAC",
        ),
        "cmq_per_rad": (
            ["cmq_mach"],
            "per rad of q c / (2 V)",
            "Cmq + Cm_alpha_dot lumped (the short-period damping with alpha_dot ~ q): tail "
            "pitch-rate term -2 eta V_H (l_h / c) a_h(M) plus its downwash-lag term times "
            "d eps / d alpha = 2 a_wb(M) / (pi A), each increased "
            f"{d.wing_body_damping_fraction:.0%} for wing and body (DATCOM Sec. 7.4; Nelson, "
            "Flight Stability and Automatic Control; Roskam, Airplane Flight Dynamics)",
        ),
        "thrust_lbf": (
            ["throttle_deg", "thrust_altitude_ft", "thrust_mach"],
            "lbf, total of two engines, along the body x-axis through the CG",
            "F100-PW-200 installed-thrust deck (Stevens & Lewis, from NASA TP-1538; "
            "data/f100_thrust_deck.json) scaled by "
            f"{d.thrust_sls_max_lbf:,.0f} / (2 x 20,000) for idle, military and maximum at Mach "
            "0-1.0 and 0-50,000 ft (T/delta linear in altitude, T linear in Mach between its "
            "points); above Mach 1.0 maximum and military follow the Mach shape of Mattingly, "
            f"Heiser & Pratt (2002) Eqs. 2.54a/b with TR = {d.throttle_ratio:g}, normalised to "
            "the deck at Mach 1.0, idle holds its Mach-1.0 value; above 50,000 ft T/delta holds "
            "its 50,000-ft value times the J79 deck's low-pressure loss (factor "
            f"{d.high_altitude_thrust_factor_70k:g} at 70,000 ft); military capped at maximum, "
            "idle at military; linear in power-lever angle "
            f"{d.throttle_min_deg:g}-{d.throttle_military_deg:g} deg (dry) and "
            f"{d.throttle_military_deg:g}-{d.throttle_max_deg:g} deg (afterburner), as the "
            "Stevens & Lewis F-16 engine model",
        ),
    }


GRIDS = {
    "alpha_deg": ("deg", "-30..-10 every 5, -10..40 every 1, 40..90 every 5"),
    "mach": ("dimensionless", "0..2.5; every 0.05 from 0.8 to 1.2"),
    "stabilator_deg": ("deg", "-25..15 every 2.5 (the stabilator limits)"),
    "cmq_mach": ("dimensionless", "same as mach"),
    "throttle_deg": ("deg power-lever angle", "20 idle, 87 military, 135 full afterburner"),
    "thrust_altitude_ft": ("ft, geometric (US Standard Atmosphere 1976)", "0..80,000 every 5,000"),
    "thrust_mach": ("dimensionless", "0..2.5 every 0.1"),
}
EDGE_BEHAVIOUR = (
    "Linear interpolation; beyond each axis the edge value is held (no extrapolation): alpha "
    "-30..90 deg, Mach 0..2.5, stabilator -25..15 deg, throttle 20..135 deg, altitude 0..80,000 "
    "ft. Idle thrust is negative where the deck's ram drag exceeds the idle gross thrust (low "
    "altitude, high subsonic Mach). Stall angles do not vary with Mach; "
    "the tail lift vector is not rotated by the downwash; thrust has no moment about the CG."
)


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """The npz file's bytes, deterministic (fixed key order, fixed zip timestamps)."""
    import io
    import zipfile

    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for key, value in arrays.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.ascontiguousarray(value, dtype=np.float64))
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, buf.getvalue())
    return out.getvalue()


def build_manifest(arrays: dict[str, np.ndarray], npz_sha256: str, d: Design = DESIGN) -> dict:
    """The manifest: parameters, per-table axes/units/provenance and design-constant sources."""
    runtime = [
        "weight_lbf", "wing_area_ft2", "span_ft", "mac_ft", "inertia_yy_slug_ft2",
        "stabilator_min_deg", "stabilator_max_deg", "throttle_min_deg", "throttle_max_deg",
        "throttle_military_deg",
    ]  # fmt: skip
    tables: dict[str, dict] = {
        axis: {
            "axes": [axis],
            "units": unit,
            "provenance": f"builder grid: {grid}",
            "size": int(arrays[axis].size),
        }
        for axis, (unit, grid) in GRIDS.items()
    }
    for name, (axes, units, provenance) in table_meta(d).items():
        tables[name] = {
            "axes": axes,
            "units": units,
            "provenance": provenance,
            "shape": list(arrays[name].shape),
        }
    design = {
        f.name: {"value": getattr(d, f.name), "source": SOURCES[f.name]} for f in fields(Design)
    }
    design["cg_mac_derived"] = {
        "value": round(centre_of_gravity_mac(d), 6),
        "source": "derived: neutral point at Mach 0.5 minus the design static margin",
    }
    return {
        "format_version": 1,
        "npz_sha256": npz_sha256,
        "parameters": {k: asdict(d)[k] for k in runtime},
        "tables": tables,
        "edge_behaviour": EDGE_BEHAVIOUR,
        "design_constants": design,
        "references": REFERENCES,
        "builder": "python -m lucontrol_env.data.build_tables",
    }


def build(out_dir: Path = DATA_DIR, d: Design = DESIGN) -> tuple[Path, Path]:
    """Regenerate the npz and manifest in ``out_dir`` from design ``d``; returns their paths."""
    unknown = set(SOURCES) - {f.name for f in fields(Design)}
    missing = {f.name for f in fields(Design)} - set(SOURCES)
    if unknown or missing:
        raise KeyError(f"design sources out of step: unknown {unknown}, missing {missing}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    arrays = build_arrays(d)
    npz_path, manifest_path = out_dir / TABLES_NAME, out_dir / MANIFEST_NAME
    data = _npz_bytes(arrays)
    manifest = build_manifest(arrays, hashlib.sha256(data).hexdigest(), d)
    text = json.dumps(manifest, indent=2) + "\n"
    atomic_write_files({npz_path: data, manifest_path: text.encode("utf-8")})
    return npz_path, manifest_path


def main(argv: list[str] | None = None) -> None:
    """Command line: ``python -m lucontrol_env.data.build_tables [--out-dir DIR]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=DATA_DIR, help="output directory")
    args = parser.parse_args(argv)
    npz_path, manifest_path = build(args.out_dir)
    print(f"wrote {npz_path} and {manifest_path}")


if __name__ == "__main__":
    main()
