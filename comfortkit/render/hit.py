"""Horizontal image translation (HIT): move the left view by -Δ/2 and the right by +Δ/2 (docs/science.md §1, §6).

Shifts are px at the per-eye unsqueezed width N (``d_new = d_old - Δ``); views may be stored at
any size (a half-SBS view is N/2 wide) and are written at any size; sub-pixel shifts are exact to
a few hundredths of a pixel (Lanczos-3). Edges:

- black (default): the |Δ|/2 px left empty on opposite edges of the two views stay black: a
  floating window that moves with the content;
- crop: both views are zoomed about their centre by ``s = N / (N - c)`` so that a band of c/2 px
  leaves every edge; every disparity is scaled by s (``d_new = s (d_old - Δ)``), which the
  trajectory accounts for (comfortkit.repositioning.zdp).

A floating window against window violations masks the left eye's left edge and the right eye's
right edge; the masked edge is then seen in front of the screen, at the mask's width as disparity.
"""

from __future__ import annotations

import cv2
import numpy as np

from comfortkit.render.align import corrected_hit_affine


def hit_affine(
    translation_px: float,
    crop_px: float,
    eye_width_px: int,
    eye_height_px: int,
    source_size: tuple[int, int],
    output_size: tuple[int, int],
) -> np.ndarray:
    """2x3 matrix taking output pixel (x, y) to the source pixel it samples (cv2.WARP_INVERSE_MAP).

    In display units (px at N x H, pixel i spans [i, i + 1)) the forward map is
    ``U' = s (U + t - N/2) + N/2``, ``V' = s (V - H/2) + H/2`` with ``s = N / (N - crop_px)``.
    """
    n, h = float(eye_width_px), float(eye_height_px)
    (w_in, h_in), (w_out, h_out) = source_size, output_size
    s = n / (n - crop_px)
    ax = w_in / (w_out * s)
    bx = (0.5 * n / w_out / s + n / 2.0 * (1.0 - 1.0 / s) - translation_px) * w_in / n - 0.5
    ay = h_in / (h_out * s)
    by = (0.5 * h / h_out / s + h / 2.0 * (1.0 - 1.0 / s)) * h_in / h - 0.5
    return np.array([[ax, 0.0, bx], [0.0, ay, by]], dtype=np.float64)


def shift_views(
    left: np.ndarray,
    right: np.ndarray,
    shift_px: float,
    eye_width_px: int,
    eye_height_px: int,
    crop_px: float = 0.0,
    output_size: tuple[int, int] | None = None,
    window_left_px: float = 0.0,
    window_right_px: float = 0.0,
    out: tuple[np.ndarray, np.ndarray] | None = None,
    right_correction: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Both views after HIT by Δ = ``shift_px`` (px at N), optional crop and floating window.

    ``output_size`` is (width, height) of each output view (default: the input view's size);
    ``window_left_px``/``window_right_px``: black bands (px at N) on the left eye's left edge and
    the right eye's right edge; ``out``: two arrays of that size to write into (e.g. the halves of
    a packed frame, from Layout.split). Without a crop the views are resized (if asked) and
    translated by a 6-tap Lanczos-3 filter; with one, a single cubic affine warp does it all.
    ``right_correction``: the right eye's alignment (render/align.py, 3x3); with it each eye is
    one cubic affine warp that also does the shift, crop and resize (still one resampling). Cubic, not
    Lanczos-4: 35 vs 154 ms a 960x1080 view, and a corrected clip re-analyses to -0.002 px, 0.001 deg,
    0.001 % (tests/test_corrections.py's limits: 0.3 px, 0.05 deg, 0.2 %).
    """
    size = output_size or (left.shape[1], left.shape[0])
    targets = out or (None, None)
    shifted = []
    for view, translation, target, correction in (
        (left, -shift_px / 2.0, targets[0], None),
        (right, shift_px / 2.0, targets[1], right_correction),
    ):
        if crop_px or right_correction is not None:
            matrix = hit_affine(translation, crop_px, eye_width_px, eye_height_px, (view.shape[1], view.shape[0]), size)
            if correction is not None:
                matrix = corrected_hit_affine(
                    matrix, correction, (view.shape[1], view.shape[0]), eye_width_px, eye_height_px
                )
            warped = cv2.warpAffine(
                view,
                matrix,
                size,
                flags=cv2.INTER_CUBIC | cv2.WARP_INVERSE_MAP,
                borderMode=cv2.BORDER_CONSTANT,
                borderValue=0,
            )
            if target is not None:
                np.copyto(target, warped)
            shifted.append(warped if target is None else target)
            continue
        if (view.shape[1], view.shape[0]) != size:
            shrinking = size[0] < view.shape[1]
            view = cv2.resize(view, size, interpolation=cv2.INTER_AREA if shrinking else cv2.INTER_CUBIC)
        shifted.append(translate(view, translation * size[0] / eye_width_px, target))
    columns = size[0] / eye_width_px
    if window_left_px > 0:
        shifted[0][:, : int(round(window_left_px * columns))] = 0
    if window_right_px > 0:
        shifted[1][:, size[0] - int(round(window_right_px * columns)) :] = 0
    return shifted[0], shifted[1]


LANCZOS_LOBES = 3


def lanczos_taps(fraction: float) -> np.ndarray:
    """The 6 normalised Lanczos-3 weights of ``out(x) = Σ_m view(x + m) w_m``, m = -3..2, for a shift right by
    ``fraction`` (0..1).
    """
    u = -np.arange(-LANCZOS_LOBES, LANCZOS_LOBES) - fraction  # the tap m = +3 sits at |u| > 3: zero
    weights = np.sinc(u) * np.sinc(u / LANCZOS_LOBES)
    return weights / weights.sum()


def translate(view: np.ndarray, shift_px: float, out: np.ndarray | None = None) -> np.ndarray:
    """``view`` moved right by ``shift_px`` (sub-pixel: Lanczos-3, normalised), black where nothing comes in.

    ``out(x) = view(x - shift_px)``: the fraction is a 6-tap horizontal filter on each channel (OpenCV
    5: twice as fast as the same taps spread over the interleaved row, same result), the integer part a
    copy into ``out`` (a new array if None; it may be a strided view).
    """
    whole = int(np.floor(shift_px))
    fraction = shift_px - whole
    if out is None:
        out = np.empty_like(view)
    if fraction > 1e-6:
        kernel = lanczos_taps(fraction).astype(np.float32)[None, :]
        view = cv2.filter2D(view, -1, kernel, anchor=(LANCZOS_LOBES, 0), borderType=cv2.BORDER_CONSTANT)
    width = view.shape[1]
    if abs(whole) >= width:
        out[...] = 0
    elif whole >= 0:
        out[:, :whole] = 0
        out[:, whole:] = view[:, : width - whole]
    else:
        out[:, width + whole :] = 0
        out[:, : width + whole] = view[:, -whole:]
    return out


def floating_window_px(
    shot: np.ndarray, front_after_px: np.ndarray, edge_front_share: np.ndarray, min_share: float = 0.01
) -> dict[int, float]:
    """Width (px at N) of the floating window each shot needs on one edge, 0 where none.

    A shot needs one when some analysed frame has more than ``min_share`` of its edge band in front
    of the screen (comfortkit.comfort.frame_stats) and content still in front after the shift;
    the window then comes as far forward as that content: its largest p99 after the shift.
    """
    widths = {}
    for number in np.unique(shot):
        inside = (shot == number) & (np.nan_to_num(edge_front_share) > min_share)
        widths[int(number)] = float(max(0.0, front_after_px[inside].max())) if inside.any() else 0.0
    return widths
