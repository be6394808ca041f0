"""Physics of the shipped airframe tables, their manifest, and the builder's determinism."""

from __future__ import annotations

import json
from dataclasses import fields

import numpy as np
import pytest

from lucontrol_env.data import build_tables
from lucontrol_env.model.airframe import MANIFEST_FILE, TABLES_FILE, file_sha256

_DEG = np.pi / 180.0


@pytest.fixture(scope="module")
def tables() -> dict[str, np.ndarray]:
    with np.load(TABLES_FILE) as data:
        return {k: data[k] for k in data.files}


@pytest.fixture(scope="module")
def manifest() -> dict:
    return json.loads(MANIFEST_FILE.read_text())


def _index(grid: np.ndarray, value: float) -> int:
    (i,) = np.flatnonzero(np.isclose(grid, value))
    return int(i)


def _lift_slope(t: dict, mach: float) -> float:
    """dCL/dalpha per rad between 0 and 4 deg at zero stabilator."""
    j, k = _index(t["mach"], mach), _index(t["stabilator_deg"], 0.0)
    i0, i4 = _index(t["alpha_deg"], 0.0), _index(t["alpha_deg"], 4.0)
    return float((t["cl"][i4, j, k] - t["cl"][i0, j, k]) / (4.0 * _DEG))


def _static_stability(t: dict, mach: float) -> float:
    """dCm/dCL between 0 and 4 deg at zero stabilator (minus the static margin)."""
    j, k = _index(t["mach"], mach), _index(t["stabilator_deg"], 0.0)
    i0, i4 = _index(t["alpha_deg"], 0.0), _index(t["alpha_deg"], 4.0)
    d_cm = t["cm"][i4, j, k] - t["cm"][i0, j, k]
    return float(d_cm / (t["cl"][i4, j, k] - t["cl"][i0, j, k]))


def _cm_delta(t: dict, mach: float, alpha_deg: float = 2.0) -> float:
    """dCm/d(delta_H) per rad between -5 and +5 deg stabilator."""
    i, j = _index(t["alpha_deg"], alpha_deg), _index(t["mach"], mach)
    km, kp = _index(t["stabilator_deg"], -5.0), _index(t["stabilator_deg"], 5.0)
    return float((t["cm"][i, j, kp] - t["cm"][i, j, km]) / (10.0 * _DEG))


def test_shapes_and_grids(tables) -> None:
    n_a, n_m, n_s = (tables[k].size for k in ("alpha_deg", "mach", "stabilator_deg"))
    for key in ("cl", "cd", "cm"):
        assert tables[key].shape == (n_a, n_m, n_s)
        assert np.all(np.isfinite(tables[key]))
    assert tables["cmq_per_rad"].shape == tables["cmq_mach"].shape
    shape = tuple(tables[k].size for k in ("throttle_deg", "thrust_altitude_ft", "thrust_mach"))
    assert tables["thrust_lbf"].shape == shape
    assert tables["alpha_deg"][0] <= -30.0 and tables["alpha_deg"][-1] >= 90.0
    assert np.all(
        np.diff(tables["alpha_deg"][(tables["alpha_deg"] >= -10) & (tables["alpha_deg"] <= 40)])
        <= 1.0
    )
    assert tables["mach"][0] == 0.0 and tables["mach"][-1] == 2.5
    assert tables["stabilator_deg"][0] == -25.0 and tables["stabilator_deg"][-1] == 15.0
    assert {20.0, 87.0, 135.0} <= set(tables["throttle_deg"].tolist())
    assert tables["thrust_altitude_ft"][-1] >= 70_000.0
    for key in ("alpha_deg", "mach", "stabilator_deg", "cmq_mach", "throttle_deg"):
        assert np.all(np.diff(tables[key]) > 0.0)


def test_lift_slope_rises_to_transonic_and_falls_beyond(tables) -> None:
    low, transonic, high = (_lift_slope(tables, m) for m in (0.2, 1.0, 2.0))
    assert transonic > 1.15 * low
    assert high < 0.75 * transonic
    assert 2.5 < low < 4.0  # per rad, low-aspect-ratio swept wing with body and tail


def test_aerodynamic_centre_moves_aft_supersonically(tables) -> None:
    subsonic = _static_stability(tables, 0.6)
    supersonic = _static_stability(tables, 1.6)
    assert subsonic < 0.0  # statically stable
    assert supersonic < subsonic - 0.1


def test_stabilator_effectiveness(tables) -> None:
    for mach in tables["mach"]:
        assert _cm_delta(tables, float(mach)) < 0.0  # trailing edge down -> nose down
    assert abs(_cm_delta(tables, 2.0)) < 0.75 * abs(_cm_delta(tables, 0.9))


def test_zero_lift_drag_rises_through_mach_one(tables) -> None:
    i, k = _index(tables["alpha_deg"], 0.0), _index(tables["stabilator_deg"], 0.0)
    cd = {m: tables["cd"][i, _index(tables["mach"], m), k] for m in (0.6, 0.8, 1.1, 1.2)}
    assert 0.012 < cd[0.6] < 0.03
    assert cd[0.8] == pytest.approx(cd[0.6], rel=0.05)
    assert cd[1.1] > 1.5 * cd[0.8] and cd[1.2] > 1.5 * cd[0.8]


def test_lift_has_a_stall_peak(tables) -> None:
    alpha = tables["alpha_deg"]
    for mach in (0.2, 0.6):
        cl = tables["cl"][:, _index(tables["mach"], mach), _index(tables["stabilator_deg"], 0.0)]
        peak = int(np.argmax(cl))
        assert 20.0 <= alpha[peak] <= 40.0
        assert 0.9 < cl[peak] < 1.6
        assert cl[_index(alpha, 60.0)] < 0.9 * cl[peak]
        assert np.all(np.diff(cl[(alpha >= -10.0) & (alpha <= 15.0)]) > 0.0)


def test_post_stall_drag_and_moment(tables) -> None:
    j, k = _index(tables["mach"], 0.4), _index(tables["stabilator_deg"], 0.0)
    i90 = _index(tables["alpha_deg"], 90.0)
    assert 1.2 < tables["cd"][i90, j, k] < 2.2  # flat plate broadside
    assert abs(tables["cl"][i90, j, k]) < 0.1
    assert tables["cm"][i90, j, k] < 0.0  # nose-down at very high alpha


def test_pitch_damping_negative(tables) -> None:
    assert np.all(tables["cmq_per_rad"] < 0.0)


def test_thrust_sea_level_static(tables) -> None:
    t = tables["thrust_lbf"]
    k_max = _index(tables["throttle_deg"], 135.0)
    assert t[k_max, 0, 0] == pytest.approx(68_000.0)
    k_mil = _index(tables["throttle_deg"], 87.0)
    assert 0.5 * 68_000.0 < t[k_mil, 0, 0] < 0.7 * 68_000.0


def test_thrust_monotone_in_throttle(tables) -> None:
    assert np.all(np.diff(tables["thrust_lbf"], axis=0) >= 0.0)
    k_mil = _index(tables["throttle_deg"], 87.0)
    assert np.all(tables["thrust_lbf"][k_mil:] >= 0.0)
    flown = tables["thrust_mach"] <= 1.6
    assert np.all(tables["thrust_lbf"][k_mil:][:, :, flown] > 0.0)


def _deck() -> dict:
    return json.loads((build_tables.DATA_DIR / "f100_thrust_deck.json").read_text())


@pytest.mark.parametrize(
    ("throttle_deg", "key"), [(135.0, "max_afterburner_lbf"), (87.0, "military_lbf")]
)
def test_thrust_ratio_follows_the_f100_deck(tables, throttle_deg, key) -> None:
    """Thrust over its sea-level-static value is the F100-PW-200 deck's, within 5 %, at Mach <= 1."""
    deck = _deck()
    table = np.asarray(deck[key])
    t = tables["thrust_lbf"][_index(tables["throttle_deg"], throttle_deg)]
    for i, mach in enumerate(deck["mach"]):
        for j, h in enumerate(deck["altitude_ft"]):
            ours = t[_index(tables["thrust_altitude_ft"], h), _index(tables["thrust_mach"], mach)]
            assert ours / t[0, 0] == pytest.approx(table[i, j] / table[0, 0], rel=0.05), (mach, h)


def test_sea_level_static_maximum_is_the_papers() -> None:
    from lucontrol_env.data.thrust_model import load_deck, power_settings_lbf

    assert power_settings_lbf(0.0, 0.0, load_deck())[2] == pytest.approx(68_000.0)


def test_thrust_is_continuous_at_mach_one() -> None:
    """The supersonic continuation meets the deck at Mach 1.0 at every altitude and power."""
    from lucontrol_env.data.thrust_model import load_deck, power_settings_lbf

    deck = load_deck()
    for h in (0.0, 15_000.0, 36_089.0, 50_000.0, 60_000.0):
        at, above = power_settings_lbf(h, 1.0, deck), power_settings_lbf(h, 1.0 + 1e-9, deck)
        np.testing.assert_allclose(above, at, rtol=1e-6)


def test_thrust_lapses_with_density_and_rises_with_ram(tables) -> None:
    t, alt, mach = tables["thrust_lbf"], tables["thrust_altitude_ft"], tables["thrust_mach"]
    for k in (_index(tables["throttle_deg"], 87.0), _index(tables["throttle_deg"], 135.0)):
        at_m05 = t[k, :, _index(mach, 0.5)]
        assert np.all(np.diff(at_m05) < 0.0)
    k = _index(tables["throttle_deg"], 135.0)
    h40 = _index(alt, 40_000.0)
    assert t[k, h40, _index(mach, 1.4)] > 1.5 * t[k, h40, _index(mach, 0.6)]


def test_manifest_matches_npz(manifest) -> None:
    assert manifest["format_version"] == 1
    assert manifest["npz_sha256"] == file_sha256(TABLES_FILE)
    p = manifest["parameters"]
    assert p["weight_lbf"] == 45_000 and p["wing_area_ft2"] == 608
    assert p["span_ft"] == 42.8 and p["mac_ft"] == 15.95
    assert 166_000 <= p["inertia_yy_slug_ft2"] <= 240_000
    assert (p["stabilator_min_deg"], p["stabilator_max_deg"]) == (-25, 15)
    assert (p["throttle_min_deg"], p["throttle_max_deg"], p["throttle_military_deg"]) == (
        20,
        135,
        87,
    )
    for name in ("cl", "cd", "cm", "cmq_per_rad", "thrust_lbf"):
        entry = manifest["tables"][name]
        assert entry["axes"] and entry["units"] and entry["provenance"]
    assert manifest["edge_behaviour"]


def test_every_design_constant_has_a_source(manifest) -> None:
    design = manifest["design_constants"]
    for f in fields(build_tables.Design):
        assert len(design[f.name]["source"]) > 20, f.name


def test_builder_is_deterministic_and_up_to_date(tmp_path, tables) -> None:
    """Two builds on one machine are the same bytes; against the shipped tables, built on another
    machine, every entry agrees to 1e-14. (numpy's vectorised sin/cos/exp may differ in the last
    bit between CPUs: the shipped CL, CD, Cm differ from a build here by at most 4.4e-16 in about
    0.6 % of their entries, the thrust and damping tables not at all.)"""
    npz_a, manifest_a = build_tables.build(tmp_path / "a")
    npz_b, _ = build_tables.build(tmp_path / "b")
    assert file_sha256(npz_a) == file_sha256(npz_b)
    with np.load(npz_a) as rebuilt:
        assert set(rebuilt.files) == set(tables)
        for key, value in tables.items():
            np.testing.assert_allclose(rebuilt[key], value, rtol=0.0, atol=1e-14, err_msg=key)
    rebuilt_manifest = json.loads(manifest_a.read_text())
    shipped_manifest = json.loads(MANIFEST_FILE.read_text())
    for doc in (rebuilt_manifest, shipped_manifest):
        doc.pop("npz_sha256")
    assert rebuilt_manifest == shipped_manifest
