"""The Lu III diagnosis (beyond the paper): the stabilator's direct lift reverses inside law III's
horizon, lu3 moves altitude the wrong way on gentle tasks and lu3-gamma does not; the section and
figure the reproduction report carries."""

from __future__ import annotations

import json

import pytest

from benchmarks.reproduction.lu3_diagnosis import diagnose, public, report_lines, write_figure


@pytest.fixture(scope="module")
def diagnosis():
    return diagnose(include_nmpc=False)


def test_direct_lift_reverses_within_the_horizon(diagnosis):
    steps, _ = diagnosis
    for s in steps:
        # Law III's second-order prediction: trailing edge down climbs ...
        assert s["predicted_dh_at_1s_ft"] > 0.0
        # ... the aircraft descends, the sign changing inside the 1 s horizon.
        assert s["true_dh_at_1s_ft"] < 0.0 and s["true_dh_at_5s_ft"] < 0.0
        assert 0.0 < s["sign_change_s"] < 1.0


def test_lu3_moves_the_wrong_way_and_lu3_gamma_repairs_it(diagnosis):
    _, flights = diagnosis
    for task, rows in flights.items():
        lu3, gamma = rows["lu3"], rows["lu3-gamma"]
        assert lu3["wrong_way_ft"] > 100.0, task
        assert gamma["finished"], task
        assert gamma["E_max_ft"] < 0.5 * lu3["E_max_ft"], task
        assert gamma["wrong_way_ft"] < 0.1 * lu3["wrong_way_ft"], task


def test_report_section_and_figure(diagnosis, tmp_path):
    pytest.importorskip("matplotlib")
    lines = report_lines(*diagnosis, figure="fig.png", level=3)
    text = "\n".join(lines)
    assert "### The stabilator's direct lift" in text and "### Flights" in text
    assert "`lu3-gamma`" in text and "![step response and flights](fig.png)" in text
    png = write_figure(*diagnosis, tmp_path / "fig.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads(json.dumps(public(*diagnosis)))  # JSON-ready, histories dropped
    assert all("_t" not in r for rows in data["flights"].values() for r in rows.values())
