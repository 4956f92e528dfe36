"""Per-frame signals of each eye from small luma views of every decoded frame (not just the analysed ones).

For each frame: the motion of each eye's picture since the previous frame (a global translation, px
at the eye size N x H: Lucas-Kanade to a few hundredths of a pixel, from the previous frame pair's motion
or from phase correlation; the two eyes of one camera move alike whatever the depth), how much each
eye changed (mean |difference| in 8-bit levels), how much the eyes differ, and each eye's brightest
level. ``not_3d.py`` and ``eye_delay.py`` read them per shot.
"""

from __future__ import annotations

import functools
import math

import av
import cv2
import numpy as np

from comfortkit.io.frames import frame_thumbnail_bgr
from comfortkit.io.source import StereoSource
from comfortkit.io.video import DecodedFrame

THUMBNAIL_WIDTH_PX = 160
"""Width of each eye's luma view (as stored), about the cut detector's."""
BLUR_PX = 5
"""Box blur of the luma views (px of the view), against film grain."""
PROFILE_ROW_STEP = 2
"""The views average at least 2 luma rows each (and as many columns as bring them to THUMBNAIL_WIDTH_PX): area
averaging, as nearest-pixel decimation aliases under a pan (3 stored px a frame against every 6th column flips the
sampled phase every frame, which read in-sync eyes as a frame apart)."""
VIEW_ROWS = 180
"""Each view row averages max(PROFILE_ROW_STEP, height // VIEW_ROWS) luma rows: 2 up to 539 rows (a 360-row
picture, as the QC accuracy matrix measures, gives 180 view rows), 3 at 540, 6 at 1080, 12 at 2160. From 360 rows up
the views are then 180-269 rows high: the size the QC matrix validates, and the eye signals' cost stops growing with
the picture's height."""
MAX_MOTION_ROWS = 24
"""Largest shift between two profiles that ``profile_shift`` looks for, in profile rows."""
REFINE_STEPS = 6
"""Most Lucas-Kanade steps of a frame's translation; it stops sooner once a step is below REFINE_DONE_PX."""
REFINE_DONE_PX = 0.01
"""px of the views."""
WARM_FIRST_STEP_PX = 0.5
"""px of the views: a refinement started from the previous frame pair's motion whose first step is larger than this
(the camera changed speed) starts again from phase correlation."""
SIGNALS = (
    "dx_left_px",
    "dx_right_px",
    "dy_left_px",
    "dy_right_px",
    "change_left",
    "change_right",
    "eye_difference",
    "peak_left",
    "peak_right",
)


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
        # numpy's stubs name the buffer types frombuffer takes; a VideoPlane is one too (it has __buffer__)
        samples = np.frombuffer(plane, np.uint8)  # type: ignore[call-overload]
        luma = samples.reshape(plane.height, plane.line_size)[:, : plane.width]
        step = max(1, frame.width // width)
        rows = max(PROFILE_ROW_STEP, plane.height // VIEW_ROWS)
        return block_means(luma, rows, step)  # each rows x step block averaged: no aliasing
    return cv2.cvtColor(frame_thumbnail_bgr(frame, width), cv2.COLOR_BGR2GRAY)


def block_means(plane: np.ndarray, rows: int, columns: int) -> np.ndarray:
    """The mean of each ``rows`` x ``columns`` block of an 8-bit plane (the partial blocks at its bottom and right
    edges left out), rounded to 8 bits: the values of ``cv2.resize`` with INTER_AREA by these whole factors, which
    rounds sum x float32(1 / area) to the nearest, ties to even (2 x 2 blocks excepted: it rounds ties up there and
    is fast there). Summed with whole-array adds, about a third less time than that resize for the 4 x 6 blocks of
    a 1080p half-SBS picture."""
    height, width = plane.shape[0] // rows, plane.shape[1] // columns
    if (rows, columns) == (2, 2) or rows * columns * 255 > np.iinfo(np.uint16).max:
        return cv2.resize(plane[: height * rows, : width * columns], (width, height), interpolation=cv2.INTER_AREA)
    row_sums = plane[0 : height * rows : rows].astype(np.uint16)
    for row in range(1, rows):
        row_sums += plane[row : height * rows : rows]
    sums = row_sums[:, 0 : width * columns : columns].copy()
    for column in range(1, columns):
        sums += row_sums[:, column : width * columns : columns]
    return np.rint(sums.astype(np.float32) * (np.float32(1) / np.float32(rows * columns))).astype(np.uint8)


class EyeSignals:
    """Collects SIGNALS for every fed frame; ``eye_width_px`` x ``eye_height_px`` is N x H (per eye, unsqueezed)."""

    def __init__(self, eye_width_px: int, eye_height_px: int):
        self.eye_width_px, self.eye_height_px = eye_width_px, eye_height_px
        self.frames: list[int] = []
        self.values: dict[str, list[float]] = {name: [] for name in SIGNALS}
        self._previous: tuple[int, bool, np.ndarray, np.ndarray, MotionTemplate, MotionTemplate] | None = None
        self._motion: tuple[tuple[float, float], ...] | None = None
        """The last fed frame pair's (left, right) motion in view px; None where it had none or a NaN."""

    def feed(self, index: int, left_s: np.ndarray, right_s: np.ndarray, keyframe: bool = False) -> None:
        """Frame ``index``'s blurred 8-bit eye views (eye_lumas): 8-bit, as are the levels compared. ``keyframe``: a
        coded keyframe, where segments (analysis/segments.py) start decoding: the motion from it to the next frame is
        estimated without the motion before it, as a segment starting there must."""
        templates = MotionTemplate(left_s), MotionTemplate(right_s)
        to_w, to_h = self.eye_width_px / left_s.shape[1], self.eye_height_px / left_s.shape[0]
        nan = float("nan")
        row = dict.fromkeys(SIGNALS, nan)
        motions: list[tuple[float, float]] = []
        if self._previous is not None and self._previous[0] == index - 1:
            _, after_keyframe, prev_left, prev_right, *previous = self._previous
            starts = self._motion if self._motion is not None and not after_keyframe else (None, None)
            for side, before, after, start in zip(("left", "right"), previous, templates, starts, strict=True):
                dx, dy = before.motion_to(after, start)
                motions.append((dx, dy))
                row[f"dx_{side}_px"], row[f"dy_{side}_px"] = dx * to_w, dy * to_h
            row["change_left"] = mean_difference(left_s, prev_left)
            row["change_right"] = mean_difference(right_s, prev_right)
        row["eye_difference"] = mean_difference(left_s, right_s)
        row["peak_left"], row["peak_right"] = float(left_s.max()), float(right_s.max())
        self._previous = (index, keyframe, left_s, right_s, *templates)
        finite = motions and all(math.isfinite(v) for motion in motions for v in motion)
        self._motion = tuple(motions) if finite else None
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


class MotionTemplate:
    """One eye view prepared as the earlier frame of a global-translation estimate (its gradients, a half-size copy)."""

    def __init__(self, view: np.ndarray):
        """``view``: an 8-bit eye view (eye_lumas)."""
        self.view = view.astype(np.float32)
        self.gx, self.gy = (  # 3x3 Sobel / 8: levels per px
            cv2.Sobel(self.view, cv2.CV_32F, dx, 1 - dx, ksize=3, scale=1 / 8, borderType=cv2.BORDER_REFLECT_101)
            for dx in (1, 0)
        )
        self._hessians: dict[int, tuple[float, float, float]] = {}

    @functools.cached_property
    def half(self) -> np.ndarray:
        """The half-size view phase correlation compares (only where a refinement has no warm start)."""
        return cv2.pyrDown(self.view)

    def motion_to(self, later: MotionTemplate, start: tuple[float, float] | None = None) -> tuple[float, float]:
        """(dx, dy): how far the picture moved right and down from this view to ``later``'s (px of the views).

        Inverse-compositional Lucas-Kanade for a translation (Baker & Matthews 2004) on the full views, over the
        interior both views still cover, refines a first guess: ``start``, the previous frame pair's motion (a
        camera keeps its speed from one frame to the next), or phase correlation of the half-size views
        (Hann-windowed, so content entering at the edges weighs little), good to about a pixel, where there is no
        ``start``, where its first step is over WARM_FIRST_STEP_PX or where it does not settle. NaN where the
        picture has no texture in some direction.
        """
        if start is not None:
            warm = self._refined(later, *start, max_first_step_px=WARM_FIRST_STEP_PX)
            if warm is not None:
                return warm
        (hx, hy), _ = cv2.phaseCorrelate(self.half, later.half, _hann(self.half.shape))
        cold = self._refined(later, 2.0 * hx, 2.0 * hy)
        return cold if cold is not None else (float("nan"), float("nan"))

    def _refined(
        self, later: MotionTemplate, px: float, py: float, max_first_step_px: float = math.inf
    ) -> tuple[float, float] | None:
        """Lucas-Kanade from (px, py) (motion_to); None where the views lack texture in some direction and, with
        ``max_first_step_px`` (a warm start), where the first step exceeds it or the steps do not settle below
        REFINE_DONE_PX within REFINE_STEPS."""
        warm = math.isfinite(max_first_step_px)
        height, width = self.view.shape
        for step in range(REFINE_STEPS):
            margin = 2 + int(math.ceil(max(abs(px), abs(py))))
            if 2 * margin + 8 > min(height, width):
                return None
            inner = (slice(margin, height - margin), slice(margin, width - margin))
            a, b, c = self._hessian(margin, inner)
            determinant = a * c - b * b
            if not determinant > 1e-6 * a * c:
                return None
            warped = cv2.warpAffine(
                later.view,
                np.array([[1, 0, px], [0, 1, py]], dtype=np.float32),
                (width, height),
                flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                borderMode=cv2.BORDER_REPLICATE,
            )
            error = cv2.subtract(warped[inner], self.view[inner])
            ex = cv2.sumElems(cv2.multiply(self.gx[inner], error))[0]
            ey = cv2.sumElems(cv2.multiply(self.gy[inner], error))[0]
            step_x, step_y = (c * ex - b * ey) / determinant, (a * ey - b * ex) / determinant
            if step == 0 and max(abs(step_x), abs(step_y)) > max_first_step_px:
                return None
            px, py = px - step_x, py - step_y
            if abs(step_x) < REFINE_DONE_PX and abs(step_y) < REFINE_DONE_PX:
                return float(px), float(py)
        return None if warm else (float(px), float(py))

    def _hessian(self, margin: int, inner: tuple[slice, slice]) -> tuple[float, float, float]:
        """(sum gx², sum gx gy, sum gy²) over the interior ``margin`` px in from each edge."""
        if margin not in self._hessians:
            gx, gy = self.gx[inner], self.gy[inner]
            xx, xy, yy = (cv2.sumElems(cv2.multiply(p, q))[0] for p, q in ((gx, gx), (gx, gy), (gy, gy)))
            self._hessians[margin] = (xx, xy, yy)
        return self._hessians[margin]


@functools.cache
def _hann(shape: tuple[int, int]) -> np.ndarray:
    return cv2.createHanningWindow(shape[::-1], cv2.CV_32F)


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
