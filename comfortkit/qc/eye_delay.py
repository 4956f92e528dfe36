"""How many frames the right eye lags the left, from each eye's motion over a shot, with its standard error.

A late eye under a horizontal pan looks like a ZDP shift (docs/science.md §8), but the motion of each
eye's picture from frame to frame is free of disparity: one camera moves both eyes alike, so if the
right eye is k frames late its motion is the left's, k frames later: ``m_R(t) = m_L(t - k)``, for
the horizontal and the vertical motion alike (motion.py measures both, px per frame). For each
candidate k (a 0.05-frame grid over ``|k| <= MAX_LAG_FRAMES``, the left series interpolated
linearly between frames) we take the mean squared difference of the two series over the same
frames; the least is the delay. + = right eye late.

Each axis is weighted by its own noise (the least mean squared difference it reaches), since a
steady pan adds scatter to the horizontal motion but no evidence. A delay shows only where the
motion changes speed: its standard error is ``se = 1 / sqrt(Σ_axes (Σ_t (dm_L/dt)² - n s²) / (s² f))``
(least squares; s² the axis' noise, which alone gives n s² of the change over n frames;
f = (1 + ρ) / (1 - ρ) for residuals correlated from frame to frame, ρ their lag-1 correlation).

The delay is *not measured* when it is not sure: too few frames; motion that changes by less
than MIN_CHANGE_PX from frame to frame or ``se > MAX_SE_FRAMES`` (a still shot, a steady pan); a
fit that explains less than MIN_EXPLAINED of the motion; or a second, far minimum that fits about
as well (motion that repeats within the search, such as a shake of a few frames' period).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAX_LAG_FRAMES = 4.0
LAG_STEP_FRAMES = 0.05
MIN_FRAMES = 24
PRECISION_PX = 0.01
"""Scatter of a frame's motion (px) below which a series is taken as no noisier: motion.py's own precision."""
MIN_CHANGE_PX = 0.05
"""Least rms change of the motion from frame to frame (px/frame per frame, at the eye size) that can show a delay: a
still or steadily moving camera shows none."""
MAX_SE_FRAMES = 0.1
"""Largest standard error of a measured delay (95 % of the estimates then within 0.2 frame)."""
MIN_EXPLAINED = 0.98
"""Share of the right eye's motion variance the delayed left eye's motion must explain (along the axis that carries
the evidence): where coding holds a smooth picture still for some frames and moves it in steps (a sky, a wall), the
two eyes step differently and the fit is worse than its scatter says. Clean textured shots explain 99.9 %."""
SURE_Z = 2.0
"""A delay is judged past a limit only when it is past it by SURE_Z standard errors."""
AMBIGUOUS_CHI2 = 9.0
"""A second minimum at least AMBIGUOUS_GAP_FRAMES away whose fit is worse by less than this (in units of the
residual variance, i.e. under 3 sigma) makes the delay ambiguous."""
AMBIGUOUS_GAP_FRAMES = 0.75


@dataclass(frozen=True)
class EyeDelay:
    """``frames``: + = right eye late (NaN = not measured); ``se_frames``: its standard error; ``reason``: why not."""

    frames: float
    se_frames: float
    reason: str = ""


def is_sure_beyond(delay_frames: float, se_frames: float, limit_frames: float) -> bool:
    """Whether a measured delay is past ``limit_frames`` by SURE_Z standard errors (the verdicts and corrections
    act only then)."""
    return bool(np.isfinite(delay_frames)) and abs(delay_frames) - SURE_Z * se_frames > limit_frames


def eye_delay(motion_left: np.ndarray, motion_right: np.ndarray) -> EyeDelay:
    """The delay from consecutive frames' motion of each eye: arrays (frames, axes) in px/frame, NaN = unknown."""
    nan = float("nan")
    left, right = np.atleast_2d(motion_left.T).T, np.atleast_2d(motion_right.T).T
    usable = np.isfinite(left).all(axis=1) & np.isfinite(right).all(axis=1)
    if usable.sum() < MIN_FRAMES:
        return EyeDelay(nan, nan, f"too few consecutive frames ({int(usable.sum())} < {MIN_FRAMES})")
    lags = np.arange(-MAX_LAG_FRAMES, MAX_LAG_FRAMES + LAG_STEP_FRAMES / 2, LAG_STEP_FRAMES)
    t = np.arange(len(left), dtype=np.float64)
    predicted = _at(left, t[None, :] - lags[:, None])  # (lags, frames, axes)
    errors = right[None] - predicted
    common = np.isfinite(errors).all(axis=(0, 2))  # the frames every lag can compare
    if common.sum() < MIN_FRAMES // 2:
        return EyeDelay(nan, nan, f"too few frames away from the shot's ends ({int(common.sum())})")
    errors = errors[:, common]
    count = int(common.sum())
    per_axis = (errors**2).mean(axis=1)  # (lags, axes): each axis' mean squared difference at each lag
    variance = per_axis.min(axis=0) * count / max(1, count - 1)  # each axis' noise floor
    weights = 1.0 / np.maximum(variance, PRECISION_PX**2)
    fit = (per_axis * weights).sum(axis=1)  # each axis weighted by its own noise
    best = int(np.argmin(fit))
    residual = errors[best]
    inflation = _correlation_inflation(residual)
    change = _at(left, t[common] - lags[best] + 0.5) - _at(left, t[common] - lags[best] - 0.5)
    signal = np.maximum(0.0, np.nansum(change**2, axis=0) - count * variance)  # less what the noise alone gives
    per_axis_information = signal * weights / inflation
    information = float(per_axis_information.sum())
    se = float(np.sqrt(1.0 / information)) if information > 0 else float("inf")
    main = int(np.argmax(per_axis_information))  # the axis that carries the evidence
    change_rms = float(np.sqrt(signal[main] / count))
    if change_rms < MIN_CHANGE_PX:
        return EyeDelay(
            nan,
            se,
            f"the motion changes too little to tell ({change_rms:.3f} px/frame from frame to frame, noise aside, "
            f"< {MIN_CHANGE_PX})",
        )
    spread = right[common, main] - right[common, main].mean()
    explained = 1.0 - float((residual[:, main] ** 2).sum() / max(1e-12, (spread**2).sum()))
    delay = float(lags[best])
    if 0 < best < len(lags) - 1:  # the parabola through the least and its neighbours
        curvature = fit[best - 1] - 2 * fit[best] + fit[best + 1]
        if curvature > 0:
            delay += 0.5 * LAG_STEP_FRAMES * (fit[best - 1] - fit[best + 1]) / curvature
    if not se <= MAX_SE_FRAMES:
        return EyeDelay(
            nan, se, f"the motion changes too little to tell (standard error {se:.2f} frames > {MAX_SE_FRAMES})"
        )
    if explained < MIN_EXPLAINED:
        return EyeDelay(
            nan,
            se,
            f"the eyes' motions match only to {100 * explained:.1f} % at the best delay ({delay:+.2f} frames; "
            f"{100 * MIN_EXPLAINED:.0f} % needed): the motion is not measured well enough",
        )
    rival = _rival_minimum(fit, best, lags)
    if rival is not None and count * ((per_axis[rival] - per_axis[best]) * weights / inflation).sum() < AMBIGUOUS_CHI2:
        return EyeDelay(
            nan,
            se,
            f"ambiguous: the eyes' motions agree at {delay:+.2f} and {lags[rival]:+.2f} frames alike "
            "(motion that repeats)",
        )
    return EyeDelay(delay, se)


def _at(series: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``series`` (frames, axes) at real frame times ``t`` (any shape), linearly interpolated; NaN outside."""
    n = len(series)
    clipped = np.clip(t, 0, n - 1)
    below = np.minimum(np.floor(clipped).astype(np.int64), n - 2)
    fraction = (clipped - below)[..., None]
    value = series[below] * (1 - fraction) + np.where(fraction > 0, series[below + 1] * fraction, 0.0)
    value[(t < 0) | (t > n - 1)] = np.nan
    return value


def _correlation_inflation(residual: np.ndarray) -> np.ndarray:
    """Per axis, (1 + ρ) / (1 - ρ) for the residuals' lag-1 correlation ρ (clipped to 0..0.9)."""
    a, b = residual[1:] - residual.mean(axis=0), residual[:-1] - residual.mean(axis=0)
    denominator = np.sqrt((a * a).sum(axis=0) * (b * b).sum(axis=0))
    rho = np.clip(
        np.divide((a * b).sum(axis=0), denominator, out=np.zeros_like(denominator), where=denominator > 0), 0.0, 0.9
    )
    return (1 + rho) / (1 - rho)


def _rival_minimum(mean_square: np.ndarray, best: int, lags: np.ndarray) -> int | None:
    """The best other local minimum at least AMBIGUOUS_GAP_FRAMES from ``best``, or None."""
    inner = np.arange(1, len(mean_square) - 1)
    local = inner[(mean_square[inner] <= mean_square[inner - 1]) & (mean_square[inner] <= mean_square[inner + 1])]
    far = local[np.abs(lags[local] - lags[best]) >= AMBIGUOUS_GAP_FRAMES]
    return int(far[np.argmin(mean_square[far])]) if len(far) else None
