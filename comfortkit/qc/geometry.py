"""Vertical misalignment of the right eye: offset, roll, scale and keystone from sparse features.

Model (coordinates relative to the frame centre c = ((W-1)/2, (H-1)/2), y down). The right eye
shows the aligned view p0 = (x_L - d, y_L), d free (depth), rotated by ``roll`` (counter-clockwise
as displayed), magnified by m = 1 + scale_pct/100, offset down by v and bent by keystone k:

    X_R = m (cos r X0 + sin r Y0),   Y_R = m (-sin r X0 + cos r Y0) + v + k (X_R / (W/2)) (Y_R / (H/2))

Only the y row is used, inverted so that it is linear in the right eye's observed position and free
of the disparity: ``y_L = a Y_R + b X_R + g + q X_n Y_n`` with a = cos r / m, b = sin r / m,
g = -a v, q = -a k. Hence roll = atan2(b, a), m = 1 / hypot(a, b), v = -g / a, k = -q / a.
``vertical_px`` is v (+ = right eye lower) at the frame centre, so a pure roll or zoom gives 0;
``keystone`` is k, the vertical offset the x·y term adds at the bottom-right corner, px at height H
(toe-in rigs show it); ``vertical_p95_px`` is the 95th percentile of |y_R - y_L| left after removing
the offset, roll and scale (keystone and lens distortion stay in it). All px are scaled to the
per-eye height H.

Features: ORB (Rublee et al. 2011) on both views, Hamming matches kept by Lowe's ratio test,
positions refined to sub-pixel by Lucas–Kanade from the left to the right view (one level: the
matched corners are within a pixel or two), then RANSAC on (a, b, g) and a least-squares refit
of all four terms on the inliers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

ORB_FEATURES = 500
ORB_LEVELS = 2
"""Pyramid levels of ORB (scale factor 1.2): the eyes differ in size by a few % at most.

With 500 features on 2 levels and an 11 px one-level Lucas–Kanade window, the per-shot medians of
generated clips (640x360, and 1080p matched at 640 px; known offset, roll, scale, gain, blur,
swapped eyes) and of the real top-bottom clip erred by at most 0.11 px at H, 0.02 deg and 0.16 %,
in a third of the time of 1000 features on 8 levels with a 15 px two-level window (at most 0.51 px,
0.05 deg and 0.14 %: a 0.8 gain shot drew its vertical offset off by 0.5 px)."""
LK_WINDOW_PX = 11
"""Lucas–Kanade window, px at the matching size (smaller windows straddle fewer depth edges)."""
RATIO_TEST = 0.75
"""Lowe's ratio: a match is kept when its distance is below 0.75 x the second best's."""
INLIER_PX = 1.0
"""RANSAC inlier threshold on the vertical residual, px at the matching height."""
MIN_INLIERS = 40
"""Fewer inlier matches than this and the geometry is not measured (NaN)."""
RANSAC_ITERATIONS = 300


@dataclass(frozen=True)
class Geometry:
    """The right eye's vertical misalignment (px at height H, degrees, %); NaN when not measured."""

    vertical_px: float
    vertical_p95_px: float
    roll_deg: float
    scale_pct: float
    keystone: float
    inliers: int
    reason: str = ""

    @classmethod
    def not_measured(cls, reason: str, inliers: int = 0) -> Geometry:
        nan = float("nan")
        return cls(nan, nan, nan, nan, nan, inliers, reason)


def matched_points(left_grey: np.ndarray, right_grey: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Corresponding points (N x 2, px) of two grey views: ORB + ratio test, refined by Lucas–Kanade."""
    orb = cv2.ORB_create(ORB_FEATURES, nlevels=ORB_LEVELS)  # type: ignore[attr-defined]  # stubs: only ORB.create
    left_keys, left_desc = orb.detectAndCompute(left_grey, None)
    right_keys, right_desc = orb.detectAndCompute(right_grey, None)
    empty = np.zeros((0, 2), np.float32)
    if left_desc is None or right_desc is None or len(left_keys) < 2 or len(right_keys) < 2:
        return empty, empty
    pairs = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(left_desc, right_desc, k=2)
    good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < RATIO_TEST * p[1].distance]
    if not good:
        return empty, empty
    left_pts = np.array([left_keys[m.queryIdx].pt for m in good], dtype=np.float32)
    right_pts = np.array([right_keys[m.trainIdx].pt for m in good], dtype=np.float32)
    refined, status, _ = cv2.calcOpticalFlowPyrLK(
        left_grey,
        right_grey,
        left_pts,
        right_pts.copy(),
        winSize=(LK_WINDOW_PX, LK_WINDOW_PX),
        maxLevel=0,
        flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
        criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 0.01),
    )
    keep = (status.ravel() == 1) & (np.abs(refined - right_pts).max(axis=1) < 2.0)
    return left_pts[keep], refined[keep]


def measure_geometry(left_rgb: np.ndarray, right_rgb: np.ndarray, eye_height_px: int, seed: int = 0) -> Geometry:
    """Fit the model of this module to the views' features; ``eye_height_px`` is H (per-eye, unsqueezed)."""
    left_grey = cv2.cvtColor(left_rgb, cv2.COLOR_RGB2GRAY)
    right_grey = cv2.cvtColor(right_rgb, cv2.COLOR_RGB2GRAY)
    left_pts, right_pts = matched_points(left_grey, right_grey)
    if len(left_pts) < MIN_INLIERS:
        return Geometry.not_measured(f"too few feature matches ({len(left_pts)} < {MIN_INLIERS})", len(left_pts))
    height, width = left_grey.shape
    cx, cy = (width - 1) / 2, (height - 1) / 2
    xr, yr = right_pts[:, 0].astype(np.float64) - cx, right_pts[:, 1].astype(np.float64) - cy
    yl = left_pts[:, 1].astype(np.float64) - cy
    design = np.column_stack([yr, xr, np.ones_like(xr), (xr / (width / 2)) * (yr / (height / 2))])
    inliers = _ransac(design[:, :3], yl, np.random.default_rng(seed))
    for _ in range(2):  # refit all four terms on the inliers, then re-select them
        if inliers.sum() < MIN_INLIERS:
            return Geometry.not_measured(
                f"too few consistent feature matches ({int(inliers.sum())} < {MIN_INLIERS})", int(inliers.sum())
            )
        coefficients = np.linalg.lstsq(design[inliers], yl[inliers], rcond=None)[0]
        inliers = np.abs(design @ coefficients - yl) < INLIER_PX
    if inliers.sum() < MIN_INLIERS:
        return Geometry.not_measured(
            f"too few consistent feature matches ({int(inliers.sum())} < {MIN_INLIERS})", int(inliers.sum())
        )
    coefficients = np.linalg.lstsq(design[inliers], yl[inliers], rcond=None)[0]
    a, b, g, q = coefficients
    to_h = eye_height_px / height
    residual = (yl - design[:, :3] @ coefficients[:3]) / a
    return Geometry(
        vertical_px=float(-g / a * to_h),
        vertical_p95_px=float(np.percentile(np.abs(residual[inliers]), 95) * to_h),
        roll_deg=math.degrees(math.atan2(b, a)),
        scale_pct=float((1.0 / math.hypot(a, b) - 1.0) * 100.0),
        keystone=float(-q / a * to_h),
        inliers=int(inliers.sum()),
    )


def _ransac(design: np.ndarray, target: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Inliers of the best of (up to) RANSAC_ITERATIONS exact fits to three distinct random matches."""
    n = len(target)
    samples = rng.integers(0, n, (RANSAC_ITERATIONS, 3))
    samples = samples[
        (samples[:, 0] != samples[:, 1]) & (samples[:, 0] != samples[:, 2]) & (samples[:, 1] != samples[:, 2])
    ]
    systems, rhs = design[samples], target[samples]
    solvable = np.abs(np.linalg.det(systems)) > 1e-6
    solutions = np.linalg.solve(systems[solvable], rhs[solvable][..., None])[..., 0]
    if len(solutions) == 0:
        return np.zeros(n, bool)
    counts = (np.abs(design @ solutions.T - target[:, None]) < INLIER_PX).sum(axis=0)
    best = solutions[int(np.argmax(counts))]
    return np.abs(design @ best - target) < INLIER_PX
