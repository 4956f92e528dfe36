"""Per-shot corrections of the right eye, planned from the analysis' QC (``Analysis.qc_shots``) for `comfort
reposition`.

Each correction is **constant per shot**, from the shot's pooled measure (the median over its
analysed frames, qc/shot.py), not a per-frame trajectory: rig errors (height, roll, zoom, a
camera's colour, eye order, timing) do not change within a shot, the per-frame estimates scatter
by about 0.1 px / 0.02 deg / 0.05 % (features), and a warp that follows that scatter would make
the right eye wobble; smoothing a constant error gives the constant back. (A zoom pull during a
shot is the exception it does not follow.)

- geometry (``correct.vertical/roll/scale``): the right eye is warped by the inverse of the
  measured offset, roll and magnification about the frame centre (render/align.py), in the same
  resampling as the HIT; keystone is measured but not corrected.
- colour (``correct.colour``): per channel in linear light, ``right' = gain * right + offset``,
  the orthogonal-regression fit of the left eye from the right on the matched pixels of each
  analysed frame (qc/colour.py), median per shot (render/colour_match.py); no richer model (no
  3-D LUT or cross-channel matrix).
- eye order (``correct.swap``): a shot whose eyes the QC found swapped gets them swapped back; the
  other measures are then of the first stored eye relative to the second and are inverted, and the
  shot's disparity statistics are negated for the ZDP plan (``swapped_shots``).
- eye timing (``correct.delay``): a right eye k frames late (``eye_delay_frames`` rounded to whole
  frames, only where the delay is past half a frame by two standard errors: a shift resting on an
  unsure delay would put a real desync into the master) is met by delaying the *left* eye by k
  frames (an early right eye: the right eye by |k|), so only past frames are needed; the first |k|
  frames of the shot repeat its first frame of that eye (``repeated_frames``). The vertical offset
  of such a shot is not corrected: it was measured between frames k apart, so the eyes' vertical
  motion is in it.

A correction below DEADBANDS (within the measurement's own scatter) is not made; a measure the QC
could not make gives no correction and a note saying so.
"""

from __future__ import annotations

import math

import numpy as np

from comfortkit.analysis.result import Analysis
from comfortkit.comfort.scoring import ShotScore
from comfortkit.errors import UserError
from comfortkit.qc.eye_delay import is_sure_beyond
from comfortkit.render.eye_corrections import ShotCorrection
from comfortkit.repositioning.recipe import Recipe

CORRECTIONS = ("vertical", "roll", "scale", "colour", "swap", "delay")
"""The recipe's ``correct.*`` switches."""
WHOLE_FRAME_DEADBAND = 0.5
"""A delay is corrected only when it is surely past this (frames), i.e. surely rounds to a whole frame or more."""
DEADBANDS = {"vertical_px": 0.1, "roll_deg": 0.02, "scale_pct": 0.05, "colour": 0.005}
"""House defaults: measured errors below these (px at H, degrees, %, relative gain) are left alone."""
COLUMNS = (
    "correct_vertical_px",
    "correct_roll_deg",
    "correct_scale_pct",
    "colour_gain_r",
    "colour_gain_g",
    "colour_gain_b",
    "colour_offset_r",
    "colour_offset_g",
    "colour_offset_b",
    "swapped",
    "delay_frames",
    "repeated_frames",
    "correction_notes",
)
"""report/zdp_shots.csv's correction columns (offsets in linear light, 0..1)."""


def correction_row(correction: ShotCorrection) -> dict:
    """A shot's correction as the values of COLUMNS."""
    return dict(
        zip(
            COLUMNS,
            (
                correction.vertical_px,
                correction.roll_deg,
                correction.scale_pct,
                *correction.colour_gain,
                *correction.colour_offset,
                correction.swapped,
                correction.delay_frames,
                correction.repeated_frames,
                "; ".join(correction.notes),
            ),
        )
    )


def enabled_corrections(recipe: Recipe) -> tuple[str, ...]:
    """The corrections a recipe switches on (``correct.<name> = true``)."""
    return tuple(name for name in CORRECTIONS if recipe[f"correct.{name}"])


def plan_corrections(analysis: Analysis, enabled: tuple[str, ...]) -> list[ShotCorrection]:
    """One ShotCorrection per shot of ``analysis`` (an Analysis with QC) for the ``enabled`` corrections."""
    if not enabled:
        return []
    if not analysis.qc_shots:
        raise UserError(
            f"The recipe's corrections ({', '.join(enabled)}) need the QC measures, which this analysis has not made."
        )
    planned = []
    for score, qc in zip(analysis.shots, analysis.qc_shots):
        notes: list[str] = []
        swapped = False
        if "swap" in enabled:
            if qc.eyes_swapped is None:
                notes.append("eye order not measured: not swapped")
            swapped = bool(qc.eyes_swapped)
        values: dict = {}
        for name, unit in (("vertical", "px"), ("roll", "deg"), ("scale", "pct")):
            measure = getattr(qc, f"{name}_{unit}")
            if name not in enabled:
                continue
            if not math.isfinite(measure):
                notes.append(f"{name} not measured: not corrected")
            elif abs(measure) >= DEADBANDS[f"{name}_{unit}"]:
                values[f"{name}_{unit}"] = float(measure)
        if "colour" in enabled:
            values |= _colour(analysis, score, swapped, notes)
        if "delay" in enabled:
            if is_sure_beyond(qc.eye_delay_frames, qc.eye_delay_se_frames, WHOLE_FRAME_DEADBAND):
                values["delay_frames"] = int(round(-qc.eye_delay_frames if swapped else qc.eye_delay_frames))
            elif not math.isfinite(qc.eye_delay_frames):
                notes.append("eye delay not measured: not corrected")
            elif abs(qc.eye_delay_frames) > WHOLE_FRAME_DEADBAND:
                notes.append(
                    f"eye delay {qc.eye_delay_frames:+.2f} ± {qc.eye_delay_se_frames:.2f} frames not surely past "
                    "half a frame: not corrected"
                )
        if values.get("delay_frames") and values.pop("vertical_px", None) is not None:
            notes.append(
                "vertical not corrected: measured with the eyes frames apart (the eyes' vertical motion is in it); "
                "re-analyse the output"
            )
        planned.append(
            ShotCorrection(
                score.shot, score.start_frame, score.end_frame, swapped=swapped, notes=tuple(notes), **values
            )
        )
    return planned


def _colour(analysis: Analysis, score: ShotScore, swapped: bool, notes: list[str]) -> dict:
    """The shot's median colour fit (gain, offset per channel), inverted for a swapped shot; {} when none is needed."""
    shot_fits = analysis.frames.rows(score.start_frame, score.end_frame).columns.get("qc_colour_fit", ())
    fits = np.array([fit for fit in shot_fits if len(fit) == 6], dtype=np.float64).reshape(-1, 6)
    if len(fits) == 0:
        notes.append("colour not measured: not corrected")
        return {}
    gain, offset = np.median(fits[:, :3], axis=0), np.median(fits[:, 3:], axis=0)
    if swapped:  # the fit took the first stored eye from the second; the first is now the right eye
        gain, offset = 1.0 / gain, -offset / gain
    if np.abs(gain - 1.0).max() < DEADBANDS["colour"] and np.abs(offset).max() < DEADBANDS["colour"]:
        return {}
    return {"colour_gain": tuple(float(g) for g in gain), "colour_offset": tuple(float(o) for o in offset)}


def swapped_shots(corrections: list[ShotCorrection]) -> frozenset[int]:
    """Numbers of the shots whose eyes are swapped back."""
    return frozenset(c.shot for c in corrections if c.swapped)
