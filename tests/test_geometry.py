"""Display geometry against hand-computed values (docs/science.md §2 worked check)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from comfortkit.comfort import BUDGET_RULES, budget_limits
from comfortkit.comfort.zone_of_comfort import comfort_zone_vergence_d
from comfortkit.display import (
    DISPLAY_PRESETS,
    ContentFieldOfView,
    Display,
    HeadsetDisplay,
    pct_to_px,
    px_to_pct,
    screen_width_m_from_diagonal_in,
)
from comfortkit.errors import UserError

TV_46 = Display("tv-46", screen_width_m_from_diagonal_in(46.0), 2.5)


def test_46_inch_screen_is_1_018_m_wide():
    assert TV_46.screen_width_m == pytest.approx(1.0184, abs=5e-4)


def test_one_degree_is_43_6_mm_or_4_3_pct_on_46_inch_at_2_5_m():
    front_pct = float(TV_46.pct_from_parallax_angle_deg(1.0))
    # By hand: θ_s = 2 atan(0.0315/2.5) = 1.4437°, θ = 2.4437°, e + p = 2·2.5·tan(1.22185°) = 0.10664 m.
    assert float(TV_46.pct_to_m(front_pct)) == pytest.approx(0.04364, abs=2e-4)
    assert front_pct == pytest.approx(4.285, abs=0.01)
    assert float(TV_46.parallax_angle_deg(front_pct)) == pytest.approx(1.0, abs=1e-9)


def test_eye_separation_is_119_px_at_1920_on_46_inch():
    assert float(pct_to_px(TV_46.divergence_pct, 1920)) == pytest.approx(0.063 / 1.0184 * 1920, rel=1e-3)
    assert round(float(pct_to_px(TV_46.divergence_pct, 1920))) == 119


def test_small_angle_approximation_holds_near_the_screen():
    pct = 0.5
    eta_rad = math.radians(float(TV_46.parallax_angle_deg(pct)))
    p = float(TV_46.pct_to_m(pct))
    assert eta_rad == pytest.approx(p / TV_46.viewing_distance_m, rel=0.01)


def test_perceived_distance_on_screen_plane_and_at_divergence():
    assert float(TV_46.perceived_distance_m(0.0)) == pytest.approx(2.5)
    assert math.isinf(float(TV_46.perceived_distance_m(-TV_46.divergence_pct)))
    # Halfway to the eye separation in front (p = e): Z = V e / 2e = V / 2.
    assert float(TV_46.perceived_distance_m(TV_46.divergence_pct)) == pytest.approx(1.25)
    assert float(TV_46.pct_from_perceived_distance_m(1.25)) == pytest.approx(TV_46.divergence_pct)


def test_percent_and_pixels_round_trip():
    np.testing.assert_allclose(px_to_pct(pct_to_px([-2.0, 0.0, 3.5], 1920), 1920), [-2.0, 0.0, 3.5])
    assert float(pct_to_px(1.0, 1920)) == pytest.approx(19.2)


def test_one_degree_rule_is_symmetric_in_angle_not_in_pct():
    limits = budget_limits("one-degree", TV_46)
    assert float(TV_46.parallax_angle_deg(limits.front_max_pct)) == pytest.approx(1.0)
    assert float(TV_46.parallax_angle_deg(-limits.behind_max_pct)) == pytest.approx(-1.0)
    assert limits.front_max_pct > limits.behind_max_pct


def test_sky_limits_are_fixed_and_divergence_tightens_on_a_cinema_screen():
    tv = budget_limits("sky", DISPLAY_PRESETS["tv-65"])
    assert (tv.front_max_pct, tv.behind_max_pct, tv.total_max_pct) == (1.0, 2.0, 3.0)
    cinema = budget_limits("sky", DISPLAY_PRESETS["cinema"])
    assert cinema.behind_max_pct == pytest.approx(0.063 / 12.0 * 100)


def test_zone_of_comfort_at_2_5_m():
    far_d, near_d = comfort_zone_vergence_d(0.4)
    assert far_d == pytest.approx((0.4 - 0.442) / 1.129)
    assert near_d == pytest.approx((0.4 + 0.626) / 1.035)
    limits = budget_limits("zone-of-comfort", TV_46)
    # Near limit Z = 1/0.9913 m; p = e (V/Z - 1); far bound beyond infinity leaves divergence.
    expected_front_m = 0.063 * (2.5 * near_d - 1.0)
    assert limits.front_max_pct == pytest.approx(expected_front_m / TV_46.screen_width_m * 100)
    assert limits.behind_max_pct == pytest.approx(TV_46.divergence_pct)


def test_zone_of_comfort_has_a_far_limit_on_a_monitor():
    monitor = DISPLAY_PRESETS["monitor-27"]
    limits = budget_limits("zone-of-comfort", monitor)
    far_d, _ = comfort_zone_vergence_d(1 / 0.7)
    assert limits.behind_max_pct == pytest.approx(-float(monitor.pct_from_perceived_distance_m(1 / far_d)))
    assert limits.behind_max_pct < monitor.divergence_pct


@pytest.mark.parametrize(
    "field,value", [("screen_width_m", -1.0), ("viewing_distance_m", 0.0), ("eye_separation_m", 63.0)]
)
def test_nonsensical_display_numbers_are_refused(field, value):
    numbers = {"screen_width_m": 1.0, "viewing_distance_m": 2.0, "eye_separation_m": 0.063} | {field: value}
    with pytest.raises(UserError, match="metres"):
        Display("custom", **numbers)


def _judged(display: Display) -> Display:
    """A preset ready to judge: a headset bound to a 60° rectilinear image (as a spatial video sets it)."""
    if isinstance(display, HeadsetDisplay):
        return display.for_content(ContentFieldOfView("rectilinear", 60.0, "test"), "test")
    return display


@pytest.mark.parametrize("display_name", DISPLAY_PRESETS)
@pytest.mark.parametrize("rule", BUDGET_RULES)
def test_every_budget_gives_sane_limits_on_every_display(rule, display_name):
    display = _judged(DISPLAY_PRESETS[display_name])
    limits = budget_limits(rule, display)
    assert limits.rule == BUDGET_RULES[rule].name == rule and BUDGET_RULES[rule].description
    assert 0 < limits.behind_max_pct <= display.divergence_pct + 1e-9  # divergence always applies: finite
    assert limits.front_max_pct > 0 and limits.total_max_pct > 0
    behind_m = float(display.perceived_distance_m(-limits.behind_max_pct))
    assert display.viewing_distance_m < behind_m  # behind the screen (inf exactly at divergence)
    if math.isfinite(limits.front_max_pct):
        assert 0 < float(display.perceived_distance_m(limits.front_max_pct)) < display.viewing_distance_m
