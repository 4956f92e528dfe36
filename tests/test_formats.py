"""Stereo formats beyond frame packing: MV-HEVC spatial video, the headset display, spherical video, photos."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import cv2
import numpy as np
import pytest
from conftest import assert_one_sentence, comfort
from test_cli_analyze import rows

from comfortkit.comfort import budget_limits
from comfortkit.disparity import Disparity
from comfortkit.display import DISPLAY_PRESETS, ContentFieldOfView, display_from_options
from comfortkit.errors import UserError
from comfortkit.groundtruth.synth import shipped_pair
from comfortkit.io.mvhevc import assign_eyes, decoded_views, eye_of_frame, is_mvhevc, views_by_instant
from comfortkit.io.open import open_stereo
from comfortkit.io.pairs import shift_image_x, shift_zdp
from comfortkit.io.photos import JpsDescriptor, jps_descriptor, read_photo, with_jps_descriptor
from comfortkit.io.spherical import (
    latitude_band_percentiles,
    latitude_scaled,
    poles_masked,
    refuse_projection,
    spherical_field_of_view,
)
from comfortkit.io.video import DecodeLog

LEFT_RED, RIGHT_RED = 200, 80
"""The shared MV-HEVC file's left eye has R = 200, its right eye R = 80 (NOTES.txt)."""


def red(frame) -> float:
    return float(frame.to_ndarray(format="rgb24")[..., 0].mean())


# ---- MV-HEVC ------------------------------------------------------------------------------------------------


def test_mvhevc_is_detected_from_the_stream_not_the_pixels(mvhevc_spatial, congo_tb):
    assert is_mvhevc(mvhevc_spatial)
    assert not is_mvhevc(congo_tb)
    source = open_stereo(mvhevc_spatial)
    assert source.layout.name == "mv-hevc"
    assert "multilayer" in source.layout_reason and "correlate" not in source.layout_reason
    assert (source.eye_width_px, source.eye_height_px) == (160, 120)  # a genuine small spatial video is accepted


def test_mvhevc_decodes_both_views_with_each_eye_from_its_side_data(mvhevc_spatial):
    source = open_stereo(mvhevc_spatial)
    log = DecodeLog()
    decoded = list(source.frames(log))
    assert [d.index for d in decoded] == list(range(10)) and not log.errors and not log.missing_frames
    for d in decoded:
        left, right = source.views_rgb(d)
        assert abs(left[..., 0].mean() - LEFT_RED) < 20 and abs(right[..., 0].mean() - RIGHT_RED) < 20
    swapped = open_stereo(mvhevc_spatial, swap_eyes=True)
    left, _ = swapped.views_rgb(next(swapped.frames(DecodeLog())))
    assert abs(left[..., 0].mean() - RIGHT_RED) < 20  # --swap-eyes overrides


def test_eyes_follow_the_side_data_whatever_order_the_views_come_in(mvhevc_spatial):
    """Taking the views in stream order would make the right eye the left one when they come reversed."""
    instants = [views for views in views_by_instant(decoded_views(mvhevc_spatial, DecodeLog()))]
    assert len(instants) == 10 and all(len(v) == 2 for v in instants)
    for views in instants:
        assert [eye_of_frame(v) for v in views] == ["left", "right"]  # what this file's side data says
        assert red(views[0]) > red(views[1])  # ... and its pixels agree
        for order in (views, views[::-1]):
            for stri_reversed in (None, False, True):  # the frames' side data wins over the box
                left, right, how = assign_eyes(list(order), stri_reversed)
                assert how == "Stereo3D side data"
                assert abs(red(left) - LEFT_RED) < 20 and abs(red(right) - RIGHT_RED) < 20


def test_without_eye_side_data_the_stri_box_decides_else_a_warning_says_so(mvhevc_spatial, congo_tb):
    import av

    with av.open(str(congo_tb)) as container:  # frames whose Stereo3D side data names no eye (packed top-bottom)
        first, second = [frame for _, frame in zip(range(2), container.decode(video=0))]
    assert eye_of_frame(first) is None
    assert assign_eyes([first, second], True)[:2] == (second, first)
    assert assign_eyes([first, second], False)[:2] == (first, second)
    assert assign_eyes([first, second], None)[2] == "unknown"
    unsure = replace(open_stereo(mvhevc_spatial), eyes_how="unknown")
    assert "--swap-eyes" in unsure.warnings[0] and "neither view" in unsure.warnings[0]


def test_mvhevc_summary_carries_the_spatial_metadata(tmp_path, cache_dir, mvhevc_spatial):
    result = comfort(
        "analyze",
        str(mvhevc_spatial),
        "-o",
        str(tmp_path / "out"),
        "--width",
        "160",
        "--display",
        "headset",
        "--budget",
        "one-degree",
        cache=cache_dir,
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    layout = summary["layout"]
    assert layout["name"] == "mv-hevc" and layout["eyes_from"] == "Stereo3D side data"
    assert layout["spatial"] == {
        "baseline_mm": 19.24,
        "hfov_deg": 63.4,
        "horizontal_disparity_adjustment_pct": 2.0,
        "hero_eye": "left",
        "projection": None,
        "eye_views_reversed": False,
    }
    assert summary["warnings"] == []
    assert summary["display"]["hfov_deg"] == 63.4 and summary["display"]["projection"] == "rectilinear"
    shot = summary["shots"][0]
    shown = summary["as_shown_after_disparity_adjustment"][0]
    assert shown["disp_p99_pct"] == pytest.approx(shot["disp_p99_pct"] - 2.0)
    assert shown["angle_p99_deg"] == pytest.approx(
        2 * math.degrees(math.atan((shot["disp_p99_pct"] - 2.0) / 100 * math.tan(math.radians(31.7))))
    )


def test_layout_mv_hevc_on_a_packed_file_is_refused(congo_tb):
    with pytest.raises(UserError, match="not multiview HEVC"):
        open_stereo(congo_tb, layout="mv-hevc")


# ---- headset display ----------------------------------------------------------------------------------------


def headset(projection: str, hfov_deg: float, **numbers):
    return display_from_options("headset", **numbers).for_content(
        ContentFieldOfView(projection, hfov_deg, "test"), "test"
    )


def test_headset_angles_are_exact_for_rectilinear_and_linear_for_equirectangular():
    flat = headset("rectilinear", 90.0)
    # 10 %W of a 90° image: f = N/2, d = N/10 centred -> 2 atan(0.05 N / (N/2)) = 2 atan(0.1), not 9°
    assert float(flat.parallax_angle_deg(10.0)) == pytest.approx(2 * math.degrees(math.atan(0.1)))
    assert float(flat.parallax_angle_deg(-10.0)) == pytest.approx(-2 * math.degrees(math.atan(0.1)))
    assert float(flat.pct_from_parallax_angle_deg(flat.parallax_angle_deg(37.0))) == pytest.approx(37.0)
    sphere = headset("equirectangular", 360.0)
    assert float(sphere.parallax_angle_deg(1.0)) == pytest.approx(3.6)  # 3840 px over 360°: 0.09375 °/px
    assert float(sphere.pct_from_parallax_angle_deg(1.0)) == pytest.approx(100 / 360)


def test_headset_budgets_are_in_degrees():
    flat = headset("rectilinear", 63.4)
    one = budget_limits("one-degree", flat)
    assert float(flat.parallax_angle_deg(one.front_max_pct)) == pytest.approx(1.0)
    assert float(flat.parallax_angle_deg(-one.behind_max_pct)) == pytest.approx(-1.0)
    # Shibata at the stated 1.5 m focal distance (0.667 D): near bound (0.667 + 0.626) / 1.035 D
    zone = budget_limits("zone-of-comfort", flat)
    near_m = 1.035 / (1 / 1.5 + 0.626)
    assert float(flat.perceived_distance_m(zone.front_max_pct)) == pytest.approx(near_m, rel=1e-6)
    assert float(flat.perceived_distance_m(-flat.divergence_pct + 1e-9)) > 1e3  # parallel lines of sight
    nearer = headset("rectilinear", 63.4, viewing_distance_m=0.8)
    assert budget_limits("zone-of-comfort", nearer).front_max_pct < zone.front_max_pct


def test_headset_needs_the_contents_field_of_view(ground_truth_clip, tmp_path, cache_dir):
    with pytest.raises(UserError, match="field of view"):
        DISPLAY_PRESETS["headset"].parallax_angle_deg(1.0)
    result = comfort(
        "analyze", str(ground_truth_clip.path), "-o", str(tmp_path / "o"), "--display", "headset", cache=cache_dir
    )
    assert_one_sentence(result, "carries none")
    with pytest.raises(UserError, match="impossible"):
        ContentFieldOfView("rectilinear", 190.0, "test")


# ---- VR180/360 ----------------------------------------------------------------------------------------------


def test_spherical_metadata_gives_the_views_field_of_view(mvhevc_spatial, congo_tb):
    fov = spherical_field_of_view(congo_tb)
    assert fov.projection == "equirectangular" and fov.hfov_deg == 360.0 and fov.latitude_range_deg == (90.0, -90.0)
    assert open_stereo(congo_tb).field_of_view == fov
    assert spherical_field_of_view(mvhevc_spatial) is None  # flat spatial video: its hfov comes from vexu instead
    with pytest.raises(UserError, match="fisheye video.*does not unwarp"):
        refuse_projection("fisheye", congo_tb)


def test_latitude_handling_scales_rows_by_cos_and_masks_the_poles():
    height = 180  # one row per degree, 90° (top) to -90°
    disparity = Disparity(np.full((height, 8), 10.0, np.float32), np.ones((height, 8), bool))
    scaled = latitude_scaled(disparity, (90.0, -90.0))
    latitudes = 89.5 - np.arange(height)
    assert np.allclose(scaled.px[:, 0], 10.0 * np.cos(np.radians(latitudes)), atol=1e-5)
    masked = poles_masked(scaled, (90.0, -90.0))
    assert np.array_equal(masked.valid[:, 0], np.abs(latitudes) <= 60.0)
    bands = latitude_band_percentiles(np.where(masked.valid, scaled.px, np.nan) * 100 / 8, (90.0, -90.0))
    assert math.isnan(bands["lat_n60_n90_p99_pct"]) and bands["lat_n0_n30_p99_pct"] == pytest.approx(125.0, abs=0.1)


@pytest.mark.slow  # the whole real 360 clip
def test_the_360_clip_is_judged_in_degrees_with_latitude_bands(tmp_path, cache_dir, congo_tb):
    out = tmp_path / "vr"
    result = comfort(
        "analyze",
        str(congo_tb),
        "-o",
        str(out),
        "--display",
        "headset",
        "--budget",
        "one-degree",
        "--analysis-fps",
        "0.5",
        "--width",
        "480",
        cache=cache_dir,
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["display"]["projection"] == "equirectangular" and summary["display"]["hfov_deg"] == 360.0
    assert summary["budget"]["front_max_pct"] == pytest.approx(100 / 360)  # 1° of a 360° image
    assert [b["south_deg"] for b in summary["latitude"]["bands"]] == [-90, -60, -30, 0, 30, 60]
    frames = rows(out / "frames.csv")
    assert "lat_n60_n90_p99_pct" in frames[0] and "lat_s30_n0_p1_pct" in frames[0]
    for row in frames:
        assert float(row["angle_p99_deg"]) == pytest.approx(3.6 * float(row["disp_p99_pct"]), abs=1e-3)


# ---- stereo photos ------------------------------------------------------------------------------------------

PHOTO_SHIFT_PX = 12.0
"""ZDP shift applied to venus (d 3..19.75 px) so the photo has content on both sides of the screen."""


@pytest.fixture(scope="module")
def venus_photo_pair():
    pair = shift_zdp(shipped_pair("venus"), PHOTO_SHIFT_PX)
    return pair.left, pair.right, float(np.nanmedian(pair.disparity_px)) * 100.0 / pair.width_px


def _jpeg(rgb: np.ndarray) -> bytes:
    return cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 97])[1].tobytes()


def write_photos(folder, left, right) -> dict[str, object]:
    """The pair as MPO (left first), JPS cross-eyed without header, JPS with a left-first header, PNS cross-eyed."""
    from PIL import Image

    folder.mkdir(parents=True, exist_ok=True)
    paths = {name: folder / name for name in ("a.mpo", "b.jps", "c.jps", "d.pns")}
    Image.fromarray(left).save(
        paths["a.mpo"], format="MPO", save_all=True, append_images=[Image.fromarray(right)], quality=97
    )
    paths["b.jps"].write_bytes(_jpeg(np.concatenate([right, left], axis=1)))
    header = JpsDescriptor(side_by_side=True, half_width=False, half_height=False, left_first=True)
    paths["c.jps"].write_bytes(with_jps_descriptor(_jpeg(np.concatenate([left, right], axis=1)), header))
    paths["d.pns"].write_bytes(
        cv2.imencode(".png", cv2.cvtColor(np.concatenate([right, left], axis=1), cv2.COLOR_RGB2BGR))[1].tobytes()
    )
    return paths


def test_photo_formats_give_the_left_view_first(tmp_path, venus_photo_pair):
    left, right, _ = venus_photo_pair
    paths = write_photos(tmp_path, left, right)
    assert (
        jps_descriptor(paths["b.jps"].read_bytes()) is None and jps_descriptor(paths["c.jps"].read_bytes()).left_first
    )
    for path in paths.values():
        read_left, read_right, how = read_photo(path)
        assert read_left.shape == left.shape, path
        assert np.abs(read_left.astype(int) - left).mean() < 3 and np.abs(read_right.astype(int) - right).mean() < 3, (
            how
        )


def test_a_folder_of_photos_is_one_report_with_a_shot_per_photo(tmp_path, venus_photo_pair, cache_dir):
    left, right, truth_p50_pct = venus_photo_pair
    write_photos(tmp_path / "photos", left, right)
    out = tmp_path / "report"
    result = comfort(
        "analyze", str(tmp_path / "photos"), "-o", str(out), "--width", str(left.shape[1]), cache=cache_dir
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["layout"]["name"] == "photos" and len(summary["layout"]["photos"]) == 4
    assert len(summary["shots"]) == 4
    assert truth_p50_pct < -0.5  # the shifted pair is mostly behind the screen: a swapped eye order would read in front
    for shot in summary["shots"]:
        assert shot["disp_p50_pct"] == pytest.approx(truth_p50_pct, abs=0.3)
        assert shot["disp_p1_pct"] < 0 < shot["disp_p99_pct"]


def test_a_mono_image_and_an_empty_folder_are_refused(tmp_path, cache_dir):
    noise = np.random.default_rng(1).integers(0, 255, (120, 320, 3), dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "mono.png"), noise)
    (tmp_path / "empty").mkdir()
    for target, message in (
        (tmp_path / "mono.png", "does not look like a stereo pair"),
        (tmp_path / "empty", "holds no stereo photo"),
    ):
        result = comfort("analyze", str(target), "-o", str(tmp_path / "o"), cache=cache_dir)
        assert (
            result.returncode == 2 and message in " ".join(result.stderr.split()) and "Traceback" not in result.stderr
        )


# ---- 10-bit input -------------------------------------------------------------------------------------------


def write_main10_sbs(path, left: np.ndarray, right: np.ndarray, frames: int = 6) -> None:
    """A full-SBS HEVC Main10 clip (libx265, yuv420p10le) of one pair."""
    import av

    h, w = (left.shape[0] // 2) * 2, (left.shape[1] // 2) * 2
    packed = np.ascontiguousarray(np.concatenate([left[:h, :w], right[:h, :w]], axis=1))
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx265", rate=24)
        stream.width, stream.height, stream.pix_fmt = 2 * w, h, "yuv420p10le"
        stream.options = {"crf": "12", "x265-params": "log-level=error"}
        for index in range(frames):
            frame = av.VideoFrame.from_ndarray(packed, format="rgb24").reformat(format="yuv420p10le")
            frame.pts = index
            container.mux(stream.encode(frame))
        container.mux(stream.encode())


def test_main10_input_is_matched_on_full_range_8_bit_views(tmp_path, venus_photo_pair, cache_dir):
    import av

    left, right, truth_p50_pct = venus_photo_pair
    clip = tmp_path / "main10.mkv"
    write_main10_sbs(clip, left, right)
    with av.open(str(clip)) as container:
        assert container.streams.video[0].codec_context.pix_fmt == "yuv420p10le"
    source = open_stereo(clip, layout="sbs")  # venus views are 1.1:1, which auto would call half-SBS
    view, _ = source.views_rgb(next(source.frames(DecodeLog())))
    original = left[: view.shape[0], : view.shape[1]]
    assert view.dtype == np.uint8 and np.abs(view.astype(int) - original).mean() < 4  # no level shift or clipping
    assert abs(int(view.max()) - int(original.max())) <= 6 and abs(int(view.min()) - int(original.min())) <= 6
    assert len(np.unique(view[..., 1])) >= 0.9 * len(np.unique(original[..., 1]))  # no banding
    out = tmp_path / "report"
    result = comfort(
        "analyze", str(clip), "-o", str(out), "--layout", "sbs", "--width", str(source.eye_width_px), cache=cache_dir
    )
    assert result.returncode == 0, result.stderr
    shot = json.loads((out / "summary.json").read_text())["shots"][0]
    assert shot["disp_p50_pct"] == pytest.approx(truth_p50_pct * left.shape[1] / source.eye_width_px, abs=0.3)


@pytest.mark.slow  # a whole reposition of the photos
def test_reposition_writes_shifted_photos_in_their_format_and_an_anaglyph(tmp_path, cache_dir):
    pair = shipped_pair("venus")  # d = 3..19.75 px: all in front, far past Sky's 1 %W
    left, right = pair.left, pair.right
    paths = write_photos(tmp_path / "photos", left, right)
    out = tmp_path / "moved"
    result = comfort(
        "reposition",
        str(tmp_path / "photos"),
        "-o",
        str(out),
        "--width",
        str(left.shape[1]),
        "--recipe",
        "tv-sky",
        cache=cache_dir,
    )
    assert result.returncode == 0, result.stderr
    plan = rows(out / "zdp.csv")
    assert len(plan) == 4
    for row, name in zip(plan, paths):
        stem, suffix = name.split(".")
        moved = out / f"{stem}.repositioned.{suffix}"
        assert (out / f"{stem}.anaglyph.png").is_file()
        new_left, new_right, how = read_photo(moved)
        assert new_left.shape == left.shape, how
        delta_px = float(row["zdp_shift_px"])
        # the shifted views are the original views moved by -Δ/2 and +Δ/2: d_new = d - Δ
        expected_left = shift_image_x(left.astype(np.float32), -delta_px / 2)
        core = slice(int(abs(delta_px)) + 8, left.shape[1] - int(abs(delta_px)) - 8)
        assert delta_px > 5.0  # pushed back
        error = np.abs(new_left[:, core].astype(np.float32) - expected_left[:, core]).mean()
        unshifted = np.abs(new_left[:, core].astype(np.float32) - left[:, core]).mean()
        assert error < 4 and error < unshifted / 2, (name, error, unshifted)
