"""Design constants of the HPA-class airframe and the source of each.

Every number the table builder (``lucontrol_env.data.build_tables``) uses is a field of
``Design``; ``SOURCES`` says where it comes from (a published figure, a named
semi-empirical method, or a stated engineering assumption). The builder copies both into the
manifest. Units are in the names (deg, ft, ft2, lbf, slug ft^2); ``_mac`` values are fractions of
the mean aerodynamic chord aft of its leading edge.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Design:
    """Design constants; the source of each is in ``SOURCES`` (degrees, ft, lbf, slug ft^2)."""

    weight_lbf: float = 45_000.0
    wing_area_ft2: float = 608.0
    span_ft: float = 42.8
    mac_ft: float = 15.95
    inertia_yy_slug_ft2: float = 190_000.0
    stabilator_min_deg: float = -25.0
    stabilator_max_deg: float = 15.0
    throttle_min_deg: float = 20.0
    throttle_max_deg: float = 135.0
    throttle_military_deg: float = 87.0
    thrust_sls_max_lbf: float = 68_000.0
    wing_sweep_le_deg: float = 45.0
    wing_taper: float = 0.25
    section_efficiency: float = 0.95
    body_lift_factor: float = 0.98
    oswald_suction_efficiency: float = 0.86
    leading_edge_suction: float = 0.9
    wing_alpha_stall_deg: float = 30.0
    wing_stall_width_deg: float = 4.0
    flat_plate_cd90: float = 1.6
    tail_area_ft2: float = 111.0
    tail_aspect: float = 2.6
    tail_sweep_le_deg: float = 50.0
    tail_taper: float = 0.35
    tail_arm_ft: float = 19.0
    tail_efficiency: float = 0.9
    tail_alpha_stall_deg: float = 25.0
    tail_cd90: float = 1.2
    ac_subsonic_mac: float = 0.18
    ac_supersonic_mac: float = 0.38
    cp_separated_mac: float = 0.50
    static_margin_subsonic: float = 0.08
    cm0: float = 0.0
    skin_friction_cfe: float = 0.0035
    wetted_area_ft2: float = 2_900.0
    stores_cd0: float = 0.003
    max_area_ft2: float = 45.0
    length_ft: float = 63.8
    wave_drag_ewd: float = 2.0
    mach_drag_divergence: float = 0.92
    throttle_ratio: float = 1.29
    wing_body_damping_fraction: float = 0.10
    high_altitude_loss_start_ft: float = 50_000.0
    high_altitude_thrust_factor_70k: float = 0.567


DESIGN = Design()

SOURCES: dict[str, str] = {
    "weight_lbf": "published: paper Sec. III and NASA CR-186019 (45,000 lb)",
    "wing_area_ft2": "published: paper Sec. III (608 ft^2)",
    "span_ft": "published: NASA CR-186019 (42.8 ft)",
    "mac_ft": "published: NASA CR-186019 (15.95 ft)",
    "inertia_yy_slug_ft2": (
        "engineering assumption: published F-15 pitch inertia is 166,000-199,000 slug ft^2 at "
        "37,000-38,400 lb; midpoint 182,500 plus the extra 6,600-8,000 lb (fuel/stores near the "
        "CG, radius of gyration about 5 ft) gives about 188,000-190,000; 190,000 used"
    ),
    "stabilator_min_deg": "published: NASA CR-186019 symmetric stabilator limit (-25 deg)",
    "stabilator_max_deg": "published: NASA CR-186019 symmetric stabilator limit (+15 deg)",
    "throttle_min_deg": "published: paper Sec. III power-lever range 20-135 deg (idle)",
    "throttle_max_deg": "published: paper Sec. III (full afterburner 135 deg)",
    "throttle_military_deg": "engineering assumption: military (max dry) power at PLA 87 deg",
    "thrust_sls_max_lbf": "published: paper Sec. III, two engines of 34,000 lbf (SLS, max AB)",
    "wing_sweep_le_deg": "published F-15 figure: leading-edge sweep 45 deg",
    "wing_taper": "engineering assumption (F-15 class trapezoidal wing, taper about 0.25)",
    "section_efficiency": "DATCOM / Raymer Ch. 12: eta = cl_alpha / (2 pi), about 0.95",
    "body_lift_factor": (
        "Raymer Ch. 12: F (S_exp / S_ref); Raymer caps the product at 0.98 when the fuselage "
        "lift factor 1.07 (1 + d/b)^2 makes it exceed one (d about 10 ft)"
    ),
    "oswald_suction_efficiency": (
        "Raymer Ch. 12 (swept wings): e = 4.61 (1 - 0.045 A^0.68) cos(L_LE)^0.15 - 3.1 = 0.86"
    ),
    "leading_edge_suction": (
        "Raymer Ch. 12 leading-edge-suction method: S about 0.9 at moderate CL subsonic, "
        "lost (S -> 0) once the leading edge is supersonic, M > 1/cos(L_LE)"
    ),
    "wing_alpha_stall_deg": (
        "engineering assumption: separation-fraction midpoint 30 deg gives a gentle stall with "
        "CL_max about 1.1-1.2 near alpha 27-30 deg at low Mach, typical of low-aspect-ratio "
        "swept fighter wings without high-lift devices"
    ),
    "wing_stall_width_deg": "engineering assumption: width of the separation blend (4 deg)",
    "flat_plate_cd90": (
        "Hoerner, Fluid-Dynamic Drag, flat-plate normal force 1.17-2.0 by aspect ratio; 1.6 for "
        "the wing-body referred to the wing area (fuselage planform adds to the wing)"
    ),
    "tail_area_ft2": "published F-15 figure: horizontal tail area 111 ft^2",
    "tail_aspect": "engineering assumption (F-15 class all-moving tail, A about 2.6)",
    "tail_sweep_le_deg": "engineering assumption (F-15 class stabilator, 50 deg leading edge)",
    "tail_taper": "engineering assumption (0.35)",
    "tail_arm_ft": (
        "engineering assumption from F-15 proportions (63.8 ft long): CG to tail aerodynamic "
        "centre about 19 ft"
    ),
    "tail_efficiency": "DATCOM / Raymer Ch. 16: tail dynamic-pressure ratio 0.85-0.95; 0.9",
    "tail_alpha_stall_deg": "engineering assumption: thin low-aspect-ratio stabilator, 25 deg",
    "tail_cd90": "Hoerner, Fluid-Dynamic Drag: flat plate of aspect ratio 2-3, about 1.2",
    "ac_subsonic_mac": (
        "Raymer Ch. 16: wing aerodynamic centre about 0.25 MAC subsonic; fuselage "
        "(Munk-Multhopp) destabilising shift about -0.07 MAC -> 0.18 MAC"
    ),
    "ac_supersonic_mac": (
        "Raymer Ch. 16: wing aerodynamic centre moves to 0.40-0.50 MAC supersonically; with "
        "the fuselage shift 0.38 MAC, reached by M 1.4 (smoothstep from M 0.9)"
    ),
    "cp_separated_mac": "Hoerner: flat-plate centre of pressure at mid-chord at alpha 90 deg",
    "static_margin_subsonic": (
        "engineering assumption: statically stable 1970s-fighter CG (no relaxed stability), "
        "8 % MAC at Mach 0.5; sets x_cg = x_np(M 0.5) - 0.08"
    ),
    "cm0": "engineering assumption: symmetric sections, camber and twist neglected (Cm0 = 0)",
    "skin_friction_cfe": (
        "Raymer Ch. 12, equivalent skin-friction coefficients: Air Force fighter 0.0035"
    ),
    "wetted_area_ft2": (
        "engineering assumption, component build-up of an F-15-class airframe: exposed wing "
        "about 830, horizontal tails 220, two vertical tails 250, fuselage and inlets about "
        "1,600 ft^2 -> 2,900 ft^2 (4.8 S)"
    ),
    "stores_cd0": "engineering assumption: missiles and pylons of the 45,000-lb loading, 0.003",
    "max_area_ft2": (
        "engineering assumption: maximum cross-section of fuselage, inlets and surfaces "
        "(about 60 ft^2) less the inlet capture area (about 15 ft^2) -> 45 ft^2"
    ),
    "length_ft": "published F-15 figure: overall length 63.8 ft",
    "wave_drag_ewd": "Raymer Ch. 12: empirical wave-drag efficiency, fighters about 1.8-2.2",
    "mach_drag_divergence": (
        "Raymer Ch. 12 drag-divergence charts for t/c about 5 % and quarter-chord sweep 39 deg: "
        "M_DD about 0.92, M_cr = M_DD - 0.08"
    ),
    "throttle_ratio": (
        "calibrated to published performance: the throttle ratio TR (Mattingly, Heiser & Pratt "
        "2002, Sec. 2.3.2, the theta0 break of Eq. 2.54a) is an engine-cycle choice not published "
        "for the F100; it only sets the supersonic Mach shape of maximum thrust above the deck's "
        "Mach 1.0. TR is the smallest value on a 0.01 grid at which the level-flight envelope "
        "reaches the paper's (and the F-15A's) maximum speed, Mach 2.5 (the tables' edge): "
        "1.29 (Mach 2.50 at 40,000 ft; 1.26 gives 2.44, 1.20 gives 2.32; benchmarks/airframe_report.py)"
    ),
    "wing_body_damping_fraction": (
        "engineering assumption (Nelson Ch. 3; Roskam Part I): the wing-body contributes about "
        "10 % of the horizontal tail's pitch-rate and downwash-lag damping of a conventional "
        "aft-tail fighter"
    ),
    "high_altitude_loss_start_ft": (
        "published afterburning-engine deck (J79, Bryson, Desai & Hoffman 1969, F-4 minimum "
        "time to climb): its thrust over the delta0-scaled Mattingly thrust is flat from 40,000 "
        "to 50,000 ft (ratio 0.96-1.00 at every Mach), so no loss below 50,000 ft"
    ),
    "high_altitude_thrust_factor_70k": (
        "same J79 deck: thrust(70,000 ft) / thrust(50,000 ft) over the Mattingly ratio, mean over "
        "Mach 0.8-1.8 = 0.567 (Reynolds-number and afterburner-combustion losses at low "
        "pressure, absent from Eqs. 2.54); applied linearly in altitude 50,000 -> 70,000 ft, "
        "held above"
    ),
}


REFERENCES: dict[str, str] = {
    "paper": "the LuControl source paper, Sec. III (aircraft model, Eqs. 15-20)",
    "NASA CR-186019": (
        "Brumbaugh, R. W., An Aircraft Model for the AIAA Controls Design Challenge, NASA "
        "CR-186019, 1991"
    ),
    "DATCOM": "Hoak, D. E. et al., USAF Stability and Control DATCOM, 1978",
    "Raymer": "Raymer, D. P., Aircraft Design: A Conceptual Approach, AIAA Education Series",
    "Mattingly": (
        "Mattingly, J. D., Heiser, W. H. and Pratt, D. T., Aircraft Engine Design, 2nd ed., "
        "AIAA, 2002, Sec. 2.3.2 (thrust lapse)"
    ),
    "Hoerner": "Hoerner, S. F., Fluid-Dynamic Drag, 1965",
    "Nelson": "Nelson, R. C., Flight Stability and Automatic Control, 2nd ed., McGraw-Hill, 1998",
    "Roskam": "Roskam, J., Airplane Flight Dynamics and Automatic Flight Controls, Part I",
    "Stevens & Lewis": (
        "Stevens, B. L. and Lewis, F. L., Aircraft Control and Simulation, Wiley (F-16 model)"
    ),
    "J79 deck": (
        "Bryson, A. E., Desai, M. N. and Hoffman, W. C., Energy-State Approximation in "
        "Performance Optimization of Supersonic Aircraft, J. Aircraft 6(6), 1969 (F-4 thrust "
        "table as printed in optimal-control example suites)"
    ),
    "US 1976": "U.S. Standard Atmosphere, 1976, NOAA-S/T 76-1562",
}
"""Full citations of the short names used in ``SOURCES``."""
