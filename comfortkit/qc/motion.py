"""Per-frame signals of each eye from small luma views of every decoded frame (not just the analysed ones).

For each frame: the vertical motion of each eye since the previous frame (px at the eye height H,
from the row profiles, so horizontal pans and disparity do not enter), how much each eye changed
(mean |difference| in 8-bit levels), how much the eyes differ, and each eye's brightest level.
``not_3d.py`` and ``eye_delay.py`` read them per shot.
"""

from __future__ import annotations

import math

import av
import cv2
import numpy as np

from comfortkit.io.video import DecodedFrame, StereoSource, frame_thumbnail_bgr

THUMBNAIL_WIDTH_PX = 160
"""Width of each eye's luma view (as stored), about the cut detector's."""
BLUR_PX = 5
"""Box blur of the luma views (px of the view), against film grain."""
PROFILE_ROW_STEP = 2
"""Row profiles keep every 2nd luma row (sub-sampled columns are averaged away)."""
MAX_MOTION_ROWS = 24
"""Largest vertical motion between two frames that is looked for, in profile rows."""
SIGNALS = ("dy_left_px", "dy_right_px", "change_left", "change_right", "eye_difference", "peak_left", "peak_right")


def eye_lumas(source: StereoSource, decoded: DecodedFrame) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) luma views of a decoded frame, 8-bit, as stored (squeezed halves stay squeezed), blurred
    BLUR_PX x BLUR_PX against grain: what EyeSignals and the adaptive sampler (sampling.py) compare."""
    if decoded.right_frame is not None:
        first, second = _luma(decoded.frame, THUMBNAIL_WIDTH_PX), _luma(decoded.right_frame, THUMBNAIL_WIDTH_PX)
    else:
        first, second = source.layout.split(_luma(decoded.frame, THUMBNAIL_WIDTH_PX * source.layout.columns))
    left, right = source.eyes(first, second)
    return cv2.blur(left, (BLUR_PX, BLUR_PX)), cv2.blur(right, (BLUR_PX, BLUR_PX))


def _luma(frame: av.VideoFrame, width: int) -> np.ndarray:
    if frame.format.name in ("yuv420p", "yuvj420p", "yuv422p", "yuv444p", "nv12"):
        plane = frame.planes[0]
        luma = np.frombuffer(plane, np.uint8).reshape(plane.height, plane.line_size)[:, : plane.width]
        step = max(1, frame.width // width)
        size = (plane.width // step, plane.height // PROFILE_ROW_STEP)  # every step-th column, every 2nd row
        cropped = luma[: size[1] * PROFILE_ROW_STEP, : size[0] * step]
        return cv2.resize(cropped, size, interpolation=cv2.INTER_NEAREST)  # a contiguous copy, faster than slicing
    return cv2.cvtColor(frame_thumbnail_bgr(frame, width), cv2.COLOR_BGR2GRAY)


class EyeSignals:
    """Collects SIGNALS for every fed frame; ``eye_height_px`` is H (per eye, unsqueezed)."""

    def __init__(self, eye_height_px: int):
        self.eye_height_px = eye_height_px
        self.frames: list[int] = []
        self.values: dict[str, list[float]] = {name: [] for name in SIGNALS}
        self._previous: tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    def feed(self, index: int, left_s: np.ndarray, right_s: np.ndarray) -> None:
        """Frame ``index``'s blurred 8-bit eye views (eye_lumas): 8-bit, as are the levels compared."""
        profiles = [mean_profile(v, axis=1) for v in (left_s, right_s)]
        to_h = self.eye_height_px / left_s.shape[0]
        nan = float("nan")
        row = dict.fromkeys(SIGNALS, nan)
        if self._previous is not None and self._previous[0] == index - 1:
            _, prev_left, prev_right, prev_pl, prev_pr = self._previous
            row["dy_left_px"] = profile_shift(prev_pl, profiles[0]) * to_h
            row["dy_right_px"] = profile_shift(prev_pr, profiles[1]) * to_h
            row["change_left"] = mean_difference(left_s, prev_left)
            row["change_right"] = mean_difference(right_s, prev_right)
        row["eye_difference"] = mean_difference(left_s, right_s)
        row["peak_left"], row["peak_right"] = float(left_s.max()), float(right_s.max())
        self._previous = (index, left_s, right_s, *profiles)
        self.frames.append(index)
        for name in SIGNALS:
            self.values[name].append(row[name])

    def record(self) -> dict:
        """JSON-ready: frames and each signal (NaN as None)."""
        clean = lambda v: None if not math.isfinite(v) else round(v, 4)  # noqa: E731
        return {"frames": self.frames, **{name: [clean(v) for v in values] for name, values in self.values.items()}}


def signals_from_record(record: dict) -> dict[str, np.ndarray]:
    """The arrays of a ``record()`` (frame indices as int, signals as float with NaN)."""
    out = {"frames": np.asarray(record["frames"], dtype=np.int64)}
    for name in SIGNALS:
        out[name] = np.array([np.nan if v is None else v for v in record[name]], dtype=np.float64)
    return out


def mean_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Mean |a - b| of two 8-bit views, in levels: how much one view changed against the other."""
    return cv2.mean(cv2.absdiff(a, b))[0]


def mean_profile(luma: np.ndarray, axis: int) -> np.ndarray:
    """Mean-free gradient of the means along ``axis``: of each row (axis 1: what a vertical move shifts, whatever
    moves sideways) or of each column (axis 0: what a horizontal move shifts)."""
    profile = np.diff(cv2.reduce(luma, axis, cv2.REDUCE_SUM, dtype=cv2.CV_32S).ravel() / luma.shape[axis])
    return profile - profile.mean()


def profile_shift(before: np.ndarray, after: np.ndarray) -> float:
    """How far ``after`` is shifted toward higher indices from ``before``, two profiles (row profiles: rows down;
    column profiles: columns right), sub-sample from the parabolic peak of the cross-correlation."""
    n = len(before)
    reach = min(MAX_MOTION_ROWS, n // 4)
    core = after[reach : n - reach]
    scores = np.correlate(before, core, "valid")[::-1]  # scores[reach + s] = core · before shifted down by s
    k = int(np.argmax(scores))
    if 0 < k < len(scores) - 1:
        a, b, c = scores[k - 1], scores[k], scores[k + 1]
        denominator = a - 2 * b + c
        offset = 0.5 * (a - c) / denominator if denominator < 0 else 0.0
    else:
        offset = 0.0
    return float(k - reach + offset)
