"""The frame table's shot pooling (as statistics.py declares it), the cache's frame entries and the decode record."""

from __future__ import annotations

import math

import numpy as np
import pytest

from comfortkit.analysis.cache import AnalysisCache
from comfortkit.analysis.decode_record import DecodeRecord
from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.shots import Shot
from comfortkit.comfort.frame_stats import frame_stats
from comfortkit.disparity import Disparity
from comfortkit.display import DISPLAY_PRESETS
from comfortkit.io.timecode import Clock
from comfortkit.qc.frame import FrameQC

TV = DISPLAY_PRESETS["tv-65"]
WIDTH = 400


def _frame(index: int, lo_px: float, hi_px: float, valid_share: float = 1.0):
    """A 20-row frame whose columns ramp from lo_px to hi_px; the right part invalid for valid_share < 1."""
    px = np.repeat(np.linspace(lo_px, hi_px, WIDTH, dtype=np.float32)[None, :], 20, axis=0)
    valid = np.zeros(px.shape, bool)
    valid[:, : int(round(WIDTH * valid_share))] = True
    return frame_stats(index, index / 24.0, Disparity(px, valid)), px[valid]


def _qc(index: int, vertical_px: float, votes: tuple[int, int]) -> FrameQC:
    return FrameQC(
        frame=index,
        vertical_px=vertical_px,
        vertical_p95_px=0.5,
        roll_deg=0.1,
        scale_pct=0.2,
        keystone=0.0,
        luma_ratio=1.0,
        colour_delta_e2000=1.5,
        sharpness_ratio=1.0,
        feature_matches=120,
        order_votes_in=votes[0],
        order_votes_swapped=votes[1],
        reason="" if math.isfinite(vertical_px) else "too few features",
    )


def test_a_shot_pools_each_statistic_as_declared():
    (a, pixels_a), (b, pixels_b), (c, _) = _frame(0, -8.0, 4.0), _frame(12, -2.0, 12.0, 0.5), _frame(24, 0.0, 1.0, 0.01)
    shot = Shot(1, 0, 35)
    qc = [_qc(0, 1.0, (10, 2)), _qc(12, float("nan"), (3, 1)), _qc(24, 3.0, (0, 0))]
    table = FrameTable.build([a, b, c], qc, [shot], TV, Clock.of_file(24.0, None))
    pooled = table.pooled()
    assert math.isnan(c.disp_p50_pct), "frame 24 has too few valid pixels for statistics"
    everything = np.concatenate([pixels_a, pixels_b]) * 100.0 / WIDTH
    for p in (1, 50, 99):  # from the summed histograms of the usable frames: percentiles of all their pixels
        assert pooled[f"disp_p{p}_pct"] == pytest.approx(np.percentile(everything, p), abs=0.02)
    assert pooled["valid_share"] == pytest.approx((1.0 + 0.5 + 0.01) / 3)  # over every analysed frame
    assert pooled["behind_share"] == pytest.approx((a.behind_share + b.behind_share) / 2)  # over the usable ones
    assert pooled["window_right_share"] == max(a.window_right_share, b.window_right_share)
    assert pooled["vertical_px"] == 2.0  # median of the frames that measured it
    assert (pooled["order_votes_in"], pooled["order_votes_swapped"]) == (13, 3)
    assert list(table.timecode) == ["00:00:00:00", "00:00:00:12", "00:00:01:00"]


def test_rows_are_a_shots_frames():
    stats = [_frame(i, -1.0, 1.0)[0] for i in (0, 5, 10, 15)]
    shots = [Shot(1, 0, 9), Shot(2, 10, 15)]
    table = FrameTable.build(stats, None, shots, TV, Clock.of_file(24.0, None))
    second = table.rows(10, 15)
    assert list(second.frame) == [10, 15] and list(second.shot) == [2, 2] and len(second.histograms) == 2
    assert not second.has_qc and "vertical_px" not in second.columns
    assert len(table.rows(6, 9)) == 0


def test_the_cache_keeps_a_frames_statistics_and_qc(tmp_path):
    cache = AnalysisCache(tmp_path, {"input": "x"})
    stats = _frame(7, -3.0, 5.0)[0]
    preview = np.zeros((4, 6, 3), np.uint8), np.zeros((4, 6), np.float32)
    cache.store_frame(stats, *preview, _qc(7, 0.25, (4, 1)))
    loaded, qc = cache.load_frame(7, with_qc=True)
    assert loaded.disp_p99_pct == stats.disp_p99_pct and loaded.time_s == stats.time_s
    np.testing.assert_array_equal(loaded.histogram, stats.histogram)
    assert loaded.histogram_first_bin == stats.histogram_first_bin
    assert qc == _qc(7, 0.25, (4, 1))
    cache.store_frame(_frame(8, -3.0, 5.0)[0], *preview)  # analysed without QC
    assert cache.load_frame(8, with_qc=False)[1] is None
    assert cache.load_frame(8, with_qc=True) is None, "a frame without the QC asked for is matched again"
    assert cache.load_frame(9, with_qc=False) is None


def test_the_decode_record_round_trips_and_an_unreadable_one_is_decoded_again(tmp_path):
    cache = AnalysisCache(tmp_path, {"input": "x"})
    assert cache.load_decode() is None
    record = DecodeRecord(
        frame_count=3,
        frame_times_s=[0.0, None, 0.083333],
        cut_frames=[2],
        errors=["frame 1: bad"],
        missing_frames=[(1, 1)],
        comfortkit="0",
        eye_signals=None,
    )
    cache.store_decode(record)
    assert cache.load_decode() == record
    (cache.folder / "decode.json").write_text(
        '{"frame_count": 3, "cut_frames": [], "errors": [], "missing_frames": []}'
    )
    assert cache.load_decode() is None, "a record from before frame times were kept"
