"""Every matcher on a real pair (venus at 320 px) on both sides of the screen, and the references failing.

The matchers come from the registry: a new one is tested here without editing this file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from comfortkit.disparity import SearchRange
from comfortkit.errors import UserError
from comfortkit.groundtruth.zdpshift import buildable_matchers, score, scored_mask
from comfortkit.io.pairs import load_shared_pair, resize_pair, shift_zdp, visible_mask
from comfortkit.matchers import DEFAULT_MATCHER, MATCHERS, create, names
from comfortkit.matchers.fill import fill_from_background

VENUS = Path(__file__).resolve().parents[1] / "comfortkit" / "data" / "pairs" / "venus"
WIDTH_PX = 320
SEARCH = SearchRange(-128 / 3, 128)  # the bench's [-128, 384] at 960 px, at 320 px
ONE_SIDED_REFERENCES = ("onesided", "reposition")
"""Search [0, d_max] only on purpose (what released matchers do); tested below for failing as they should."""
SIGNED = [name for name in buildable_matchers()[0] if name not in ONE_SIDED_REFERENCES]
"""Every registered matcher that builds without user options (raft needs weights: tests/test_neural.py)."""


@pytest.fixture(scope="module")
def venus():
    return resize_pair(load_shared_pair(VENUS), WIDTH_PX)  # d = 2.2 .. 14.6 px


def epe_px(name: str, pair, delta_px: int, search: SearchRange = SEARCH) -> float:
    shifted = shift_zdp(pair, delta_px)
    disparity = create(name).match(shifted.left, shifted.right, search)
    return score(
        disparity.px,
        disparity.valid,
        shifted.disparity_px,
        scored_mask(shifted.disparity_px, visible_mask(pair.disparity_px)),
    )["epe_px"]


# c2f / dis / sgbm measured 0.20-0.21 / 0.24-0.25 / 0.20 px over the three shifts; the bound leaves room for OpenCV.
# Δ = +16: 90 % of venus behind the screen (d down to -13.8 px); Δ = -16: all of it in front (d 18 .. 31 px).
@pytest.mark.parametrize("name", SIGNED)
@pytest.mark.parametrize("delta_px", [-16, 0, 16])
def test_signed_matchers_are_accurate_in_front_of_and_behind_the_screen(venus, name, delta_px):
    assert epe_px(name, venus, delta_px) < 0.4


def test_one_sided_reference_collapses_once_the_scene_goes_behind_the_screen(venus):
    at_zero, at_plus_32 = epe_px("onesided", venus, 0), epe_px("onesided", venus, 11)  # Δ = +32 at 960 px
    assert at_zero < 0.35 and at_plus_32 > 10 * at_zero  # measured 0.23 -> 16 px


def test_reposition_reference_holds_until_the_scene_passes_its_fixed_shift(venus):
    # r = round(2.9 % of 320) = 9 px: fine while d > -9, broken at Δ = +21 (d down to -18.8 px)
    assert epe_px("reposition", venus, 11) < 0.35
    assert epe_px("reposition", venus, 21) > 5


def test_default_matcher_works_far_behind_the_screen(venus):
    """Δ = +32 at 320 px is +96 at 960: the whole scene 17 .. 30 px behind the screen."""
    assert epe_px(DEFAULT_MATCHER, venus, 32) < 0.35


@pytest.mark.parametrize("name", SIGNED)
def test_matchers_keep_to_the_signed_range_they_are_given(venus, name):
    narrow = SearchRange(-4.0, 6.0)
    disparity = create(name).match(venus.left, venus.right, narrow)
    assert disparity.px.dtype == np.float32 and disparity.px.shape == venus.disparity_px.shape
    assert disparity.px.min() >= -4.0 and disparity.px.max() <= 6.0
    outside = venus.disparity_px > 8
    assert disparity.valid[outside].mean() < 0.05 < 0.8 < disparity.valid[~outside].mean()  # measured 0.02 / 0.83-0.89


def test_coarse_pass_finds_the_scene_range_after_a_shift(venus):
    shifted = shift_zdp(venus, 16)
    scene = create("c2f").scene_range(shifted.left, shifted.right, SEARCH)
    low, high = np.percentile(shifted.disparity_px, [1, 99])
    assert scene.min_px <= low and scene.max_px >= high
    assert scene.max_px - scene.min_px <= 48  # far narrower than the 171-px search range


def test_background_fill_takes_the_farther_neighbour_on_the_row():
    px = np.array([[5.0, 0.0, 0.0, -2.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0]], np.float32)
    valid = np.array([[True, False, False, True, False], [False] * 5])
    filled = fill_from_background(px, valid)
    np.testing.assert_array_equal(filled[0], [5.0, -2.0, -2.0, -2.0, -2.0])
    np.testing.assert_array_equal(filled[1], [-2.0] * 5)  # a row with nothing valid takes the farthest value


@pytest.mark.parametrize("name", MATCHERS)
def test_every_registered_matcher_names_a_class_that_matches(name):
    entry = MATCHERS[name]
    assert entry.description and callable(getattr(entry.load(), "match", None))


def test_registry_holds_the_default_and_both_references_and_names_them_all_when_asked_for_another():
    assert {DEFAULT_MATCHER, *ONE_SIDED_REFERENCES} <= set(names())
    with pytest.raises(UserError, match="Unknown matcher 'magic'; choose one of: " + ", ".join(names())):
        create("magic")
