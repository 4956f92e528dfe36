"""The QC validation matrix: shots with one known defect each, over many scenes, camera motions, magnitudes and
bit rates, analysed at default settings; per measure, detection and false-alarm rates and the error of its value.

Each shot is rendered by ``comfortkit.synth`` from a real left view and its ground-truth disparity (the
right view is re-rendered, so the pair itself is exactly aligned), with film grain, then one defect on
the right eye at half its limit, at it and at twice it (QCLimits; the blur's sigma from the sharpness
ratio it gives at the 640 px matching width, qc/limits.py; swapped, identical and frozen eyes are
all or nothing). Scenes: every stereo pair reachable (the shipped Middlebury pairs, scikit-image's
motorcycle, the Middlebury 2005 pairs of a shared data folder) and three smooth pictures with
little texture (``sky``, ``water``, ``wall``). ``benchmarks/qc_accuracy.py`` runs the full matrix
and writes the table; ``tests/test_qc_validation.py`` a small one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from comfortkit import constants
from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.comfort.scoring import ShotScore
from comfortkit.groundtruth.synth import EyeDefects, Pan, ShotSpec, generate_clip, shipped_pair
from comfortkit.io.pairs import SHARED_PAIRS, StereoPair, load_shared_pair, motorcycle
from comfortkit.qc.limits import QCLimits
from comfortkit.qc.shot import ShotQC

SHIPPED_SCENES = ("tsukuba", "venus", "teddy")
SMOOTH_SCENES = ("sky", "water", "wall")
MOTIONS = ("static", "pan", "tilt", "pan+tilt", "handheld", "zoom")
MAGNITUDES = (0.5, 1.0, 2.0)
"""Multiples of the measure's limit."""
BLUR_SIGMA_AT_LIMIT_PX = {0.5: 0.4, 1.0: 0.6, 2.0: 1.0}
"""Gaussian sigma (px at the 640 px matching width) giving about half, the whole and twice the sharpness limit."""
DELAY_FRAMES = {0.5: 0.25, 1.0: 0.5, 2.0: 1.0, 4.0: 2.0}
"""Right-eye delays (frames) as multiples of the 0.5-frame limit."""
KEYSTONE_PX = 4.0
"""Keystone at the limit, px at 1080 lines (not judged: a house scale for the error table only)."""
BINARY_DEFECTS = ("swapped", "identical", "frozen")
SHOT_FRAMES = 48
GRAIN_SIGMA = 2.0
CRFS = (16, 28)
"""The two H.264 qualities (x264 CRF, preset veryfast): a master's and a heavily compressed proxy's."""


@dataclass(frozen=True)
class Measure:
    """A QC measure: the phrase that starts its reasons, its ShotQC value (None: a yes/no finding) and the
    tolerance its value should meet (the QC's accuracy targets: vertical ±0.3 px, roll ±0.1°, scale ±0.3 %, luma
    ratio ±0.02, eye delay ±0.25 frame; keystone ±0.5 px, a house value)."""

    name: str
    phrase: str
    value: str | None
    tolerance: float | None = None
    judged: bool = True
    """False for a measure with no limit (reported, never a verdict)."""


MEASURES = (
    Measure("vertical", "vertical offset", "vertical_px", 0.3),
    Measure("roll", "roll", "roll_deg", 0.1),
    Measure("scale", "scale", "scale_pct", 0.3),
    Measure("keystone", "keystone", "keystone", 0.5, judged=False),
    Measure("luma", "luma ratio", "luma_ratio", 0.02),
    Measure("colour", "colour difference", "colour_delta_e2000"),
    Measure("sharpness", "sharpness ratio", "sharpness_ratio"),
    Measure("swapped", "swapped eyes", None),
    Measure("not-3d", "not 3-D", "not_3d_share"),
    Measure("delay", "eye delay", "eye_delay_frames", 0.25),
)
TARGETS = {
    "vertical": ("vertical",),
    "roll": ("roll",),
    "scale": ("scale",),
    "keystone": ("keystone",),
    "gain": ("luma", "colour"),
    "blur": ("sharpness",),
    "swapped": ("swapped",),
    "identical": ("not-3d",),
    "frozen": ("not-3d",),
    "delay": ("delay",),
}
"""The measures a defect is meant to set off (a gain also moves CIEDE2000: that is a detection, not a false alarm)."""


@dataclass(frozen=True)
class Case:
    """One shot of the matrix: scene, camera motion, defect (or "clean") and its magnitude (x the limit)."""

    scene: str
    motion: str
    defect: str
    magnitude: float
    crf: int

    def truth(self, eye_height_px: int) -> dict[str, float]:
        """Each value measure's true value for this shot."""
        limits = QCLimits()
        m = self.magnitude if self.defect != "clean" else 0.0
        return {
            "vertical": m * limits.vertical_limit_px(eye_height_px) if self.defect == "vertical" else 0.0,
            "roll": m * limits.roll_max_deg if self.defect == "roll" else 0.0,
            "scale": m * limits.scale_max_pct if self.defect == "scale" else 0.0,
            "keystone": m * KEYSTONE_PX * eye_height_px / 1080 if self.defect == "keystone" else 0.0,
            "luma": 1.0 - m * limits.luma_ratio_tolerance if self.defect == "gain" else 1.0,
            "delay": DELAY_FRAMES[m] if self.defect == "delay" else 0.0,
        }

    def defects(self, eye_width_px: int, eye_height_px: int) -> EyeDefects:
        truth = self.truth(eye_height_px)
        if self.defect in ("vertical", "roll", "scale", "keystone"):
            name = {"vertical": "vertical_px", "roll": "roll_deg", "scale": "scale_pct", "keystone": "keystone_px"}
            warp: dict[str, Any] = {name[self.defect]: truth[self.defect]}
            return EyeDefects(**warp)
        if self.defect == "gain":
            return EyeDefects(gain_rgb=(truth["luma"],) * 3)
        if self.defect == "blur":
            return EyeDefects(blur_sigma_px=BLUR_SIGMA_AT_LIMIT_PX[self.magnitude] * eye_width_px / 640)
        if self.defect == "swapped":
            return EyeDefects(swapped=True)
        if self.defect in ("identical", "frozen"):
            return EyeDefects(not_3d=self.defect)
        if self.defect == "delay":
            return EyeDefects(delay_frames=truth["delay"])
        return EyeDefects()


def camera(motion: str, eye_width_px: int, eye_height_px: int, seed: int) -> Pan | None:
    """The camera move of a motion name, scaled from 1080p: pan 6 px/frame, tilt a 6 px sine of 24 frames'
    period, hand-held a shake of up to 4 px, zoom 3 % over the shot."""
    x, y = 6.0 * eye_width_px / 1920, 6.0 * eye_height_px / 1080
    return {
        "static": None,
        "pan": Pan(x, 0.0, 24.0),
        "tilt": Pan(0.0, y, 24.0),
        "pan+tilt": Pan(x, y, 24.0),
        "handheld": Pan(0.0, 0.0, 24.0, jitter_px=4.0 * eye_height_px / 1080, seed=seed),
        "zoom": Pan(0.0, 0.0, 24.0, zoom_pct=3.0),
    }[motion]


def scenes(shared_pairs: Path | None) -> dict[str, StereoPair]:
    """Every scene reachable: the shipped pairs, motorcycle, the shared folder's other pairs, the smooth pictures."""
    found = {name: shipped_pair(name) for name in SHIPPED_SCENES}
    found["motorcycle"] = motorcycle()
    if shared_pairs is not None:
        for name in SHARED_PAIRS:
            if name not in found and (shared_pairs / name / "left.png").exists():
                found[name] = load_shared_pair(shared_pairs / name)
    return found | {name: smooth_scene(name) for name in SMOOTH_SCENES}


def smooth_scene(name: str, width: int = 960, height: int = 540) -> StereoPair:
    """A picture with little texture and known depth (px at ``width``): ``sky`` (a blue gradient with faint
    clouds, far behind the screen), ``water`` (low ripples on a ground plane rising from behind to in front),
    ``wall`` (faint plaster on a wall slanting in depth from left to right)."""
    rng = np.random.default_rng(SMOOTH_SCENES.index(name))
    y, x = np.mgrid[0:height, 0:width].astype(np.float32)
    noise: np.ndarray = cv2.GaussianBlur(rng.normal(0, 1, (height, width)).astype(np.float32), (0, 0), 12)
    noise /= noise.std()
    if name == "sky":
        base = np.stack([150 + 60 * y / height, 180 + 40 * y / height, 235 + 10 * y / height], axis=-1)
        picture = base + 10 * noise[..., None]
        disparity = -12.0 + 4.0 * y / height
    elif name == "water":
        ripples = np.sin(2 * np.pi * y / (6 + 20 * y / height) + 3 * noise)
        picture = np.stack([40 + 0 * y, 90 + 0 * y, 120 + 0 * y], axis=-1) + (8 * ripples + 4 * noise)[..., None]
        disparity = -6.0 + 14.0 * y / height
    else:
        plaster = cv2.GaussianBlur(rng.normal(0, 1, (height, width)).astype(np.float32), (0, 0), 1.5)
        picture = np.full((height, width, 3), (196, 184, 170), np.float32) + (6 * noise + 5 * plaster)[..., None]
        disparity = -4.0 + 10.0 * x / width
    left = np.clip(np.rint(picture), 0, 255).astype(np.uint8)
    return StereoPair(name, left, left, disparity.astype(np.float32))


def full_matrix(scene_names: Iterable[str]) -> list[Case]:
    """Clean shots for every scene x motion x bit rate; each defect x magnitude on every scene, the motion and
    bit rate turning with the scene."""
    scene_names = list(scene_names)
    cases = [Case(s, m, "clean", 0.0, crf) for s in scene_names for m in MOTIONS for crf in CRFS]
    variants = [(d, m) for d in ("vertical", "roll", "scale", "keystone", "gain", "blur") for m in MAGNITUDES]
    variants += [(d, 2.0) for d in BINARY_DEFECTS] + [("delay", m) for m in DELAY_FRAMES]
    for v, (defect, magnitude) in enumerate(variants):
        for i, scene in enumerate(scene_names):
            motion = _moving(v + i) if defect in ("delay", "frozen") else MOTIONS[(v + i) % len(MOTIONS)]
            cases.append(Case(scene, motion, defect, magnitude, CRFS[(v + i) % len(CRFS)]))
    return cases


def small_matrix(scene_names: Iterable[str]) -> list[Case]:
    """Every scene once clean and once with a defect at twice its limit, motions and defects turning."""
    defects = ("vertical", "roll", "scale", "gain", "swapped", "identical", "frozen", "delay", "blur")
    cases = []
    for i, scene in enumerate(scene_names):
        cases.append(Case(scene, MOTIONS[i % len(MOTIONS)], "clean", 0.0, CRFS[i % 2]))
        defect = defects[i % len(defects)]
        magnitude = 4.0 if defect == "delay" else 2.0
        motion = _moving(i) if defect in ("delay", "frozen") else MOTIONS[(i + 3) % len(MOTIONS)]
        cases.append(Case(scene, motion, defect, magnitude, CRFS[(i + 1) % 2]))
    return cases


def timing_matrix(scene_names: Iterable[str]) -> list[Case]:
    """The eye-delay check under the camera of a moving shot (pan + tilt) on every scene: clean, a vertical offset and
    swapped eyes at twice their limits (where a false delay showed before), and each delay; bit rates turning."""
    variants = [("clean", 0.0), ("vertical", 2.0), ("swapped", 2.0)] + [("delay", m) for m in DELAY_FRAMES]
    return [
        Case(scene, "pan+tilt", defect, magnitude, CRFS[(i + k) % len(CRFS)])
        for i, scene in enumerate(scene_names)
        for k, (defect, magnitude) in enumerate(variants)
    ]


def _moving(i: int) -> str:
    """A delay shows only where the motion changes speed, a frozen eye only where the camera moves (a still
    camera's frozen eye is still a good picture): the matrix puts them under tilt, pan + tilt or a hand-held shake."""
    return ("tilt", "pan+tilt", "handheld")[i % 3]


@dataclass(frozen=True)
class ShotResult:
    """One analysed shot: its case, the value of each measure (NaN = not measured) and which measures flagged it."""

    case: Case
    values: dict[str, float]
    flagged: tuple[str, ...]
    truth: dict[str, float]
    notes: tuple[str, ...]


def run_cases(
    cases: list[Case],
    pairs: dict[str, StereoPair],
    folder: Path,
    eye_width_px: int = 960,
    eye_height_px: int = 540,
    frames: int = SHOT_FRAMES,
    shots_per_clip: int = 24,
    on_clip: Callable[[int, int, int], None] | None = None,
    grain_seed: int | None = None,
    matching_width_px: int = constants.MATCHING_WIDTH_PX,
) -> list[ShotResult]:
    """Render the cases as clips (by bit rate, ``shots_per_clip`` shots each, cuts given), analyse each at default
    settings (matched at ``matching_width_px``) and read every shot's QC.

    ``grain_seed``: the first clip's grain seed, the next clip's one more (``generate_clip``), so each clip's grain is
    the same whatever ran before; None draws the grain on from OpenCV's generator as it stands."""
    results: list[ShotResult] = []
    by_crf = {crf: [c for c in cases if c.crf == crf] for crf in CRFS}
    clip_number = 0
    for crf, group in by_crf.items():
        for start in range(0, len(group), shots_per_clip):
            chunk = group[start : start + shots_per_clip]
            specs = [
                ShotSpec(
                    c.scene,
                    frames,
                    0.0 if c.scene in SMOOTH_SCENES else zero_parallax_shift(pairs[c.scene], eye_width_px),
                    pan=camera(c.motion, eye_width_px, eye_height_px, seed=start + k),
                    defects=c.defects(eye_width_px, eye_height_px),
                )
                for k, c in enumerate(chunk)
            ]
            clip_number += 1
            clip = generate_clip(
                folder / f"matrix_{clip_number:03d}_crf{crf}.mp4",
                specs,
                eye_width_px=eye_width_px,
                eye_height_px=eye_height_px,
                crf=crf,
                pairs=pairs,
                grain_sigma=GRAIN_SIGMA,
                grain_seed=None if grain_seed is None else grain_seed + clip_number - 1,
                disocclusion="mirror",
            )
            settings = AnalysisSettings(
                layout="hsbs",
                cut_frames=tuple(clip.cut_frames),
                cache_root=folder / "cache",
                matching_width_px=matching_width_px,
            )
            analysis = analyze(clip.path, settings)
            for case, score, qc in zip(chunk, analysis.shots, analysis.qc_shots, strict=True):
                results.append(shot_result(case, score, qc, eye_height_px))
            if on_clip:
                on_clip(clip_number, len(results), len(cases))
    return results


def zero_parallax_shift(pair: StereoPair, eye_width_px: int) -> float:
    """The ZDP shift (px at the eye width) that puts the pair's median disparity at the screen, as a
    stereographer would: content on both sides of the screen."""
    if pair.disparity_px is None:
        raise ValueError(f"pair '{pair.name}' has no ground truth")
    finite = pair.disparity_px[np.isfinite(pair.disparity_px)]
    return float(np.median(finite)) * eye_width_px / pair.width_px


def shot_result(case: Case, score: ShotScore, qc: ShotQC, eye_height_px: int) -> ShotResult:
    values = {m.name: float(getattr(qc, m.value)) for m in MEASURES if m.value}
    values["swapped"] = math.nan if qc.eyes_swapped is None else float(qc.eyes_swapped)
    flagged = tuple(
        m.name for m in MEASURES if any(r.split(":", 1)[1].strip().startswith(m.phrase) for r in score.reasons)
    )
    return ShotResult(case, values, flagged, case.truth(eye_height_px), score.notes)


@dataclass(frozen=True)
class Rate:
    """``hits`` of ``total`` shots; ``unmeasured``: shots of the group left out as not measured."""

    hits: int
    total: int
    unmeasured: int = 0

    @property
    def pct(self) -> float:
        return 100.0 * self.hits / self.total if self.total else math.nan

    def __str__(self) -> str:
        digits = 1 if 0 < self.pct < 1 else 0
        shown = f"{self.pct:.{digits}f} % ({self.hits}/{self.total})" if self.total else "–"
        return shown + (f", {self.unmeasured} not measured" if self.unmeasured else "")


def _measured(result: ShotResult, measure: Measure) -> bool:
    key = measure.name if measure.value or measure.name == "swapped" else None
    return key is None or math.isfinite(result.values.get(key, math.nan))


def summarise(results: list[ShotResult]) -> dict[str, dict]:
    """Per measure: detection at each magnitude, false alarms on clean shots and on shots with another defect,
    median and p95 |error| where measured, share within tolerance, and the not-measured share."""
    table: dict[str, dict] = {}
    for measure in MEASURES:
        targeted = [r for r in results if measure.name in TARGETS.get(r.case.defect, ())]
        others = [r for r in results if r.case.defect != "clean" and measure.name not in TARGETS.get(r.case.defect, ())]
        clean = [r for r in results if r.case.defect == "clean"]
        row: dict = {
            "false_alarms_clean": Rate(sum(measure.name in r.flagged for r in clean), len(clean)),
            "false_alarms_other": Rate(sum(measure.name in r.flagged for r in others), len(others)),
            "detection": {
                m: Rate(
                    sum(measure.name in r.flagged for r in group if _measured(r, measure)),
                    sum(_measured(r, measure) for r in group),
                    sum(not _measured(r, measure) for r in group),
                )
                for m in sorted({r.case.magnitude for r in targeted})
                for group in [[r for r in targeted if r.case.magnitude == m]]
            },
        }
        if measure.tolerance is not None:
            judged = [r for r in results if r.case.defect not in ("identical", "frozen", "swapped")]
            measured = [r for r in judged if math.isfinite(r.values[measure.name])]
            errors = np.array([abs(r.values[measure.name] - r.truth[measure.name]) for r in measured])
            row |= {
                "not_measured": Rate(len(judged) - len(measured), len(judged)),
                "error_median": float(np.median(errors)) if len(errors) else math.nan,
                "error_p95": float(np.percentile(errors, 95)) if len(errors) else math.nan,
                "within_tolerance": Rate(int((errors <= measure.tolerance).sum()), len(errors)),
                "tolerance": measure.tolerance,
            }
        table[measure.name] = row
    return table
