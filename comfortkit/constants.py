"""The seed paper's constants and the analysis defaults, in one place (no imports: the CLI reads them for --help).

Paper: "Disparity Has a Sign" (the seed paper of signed matching); its protocol as comfortkit
runs it: docs/science.md §4. Disparity d = x_L - x_R in px
(d > 0 in front of the screen); Δ is the ZDP shift, d_new = d_old - Δ.
"""

# ---- the seed paper ------------------------------------------------------------------------------
REFERENCE_WIDTH_PX = 960
"""Width at which the paper infers and states Δ, the search range and its errors ("All models infer at a
fixed width of 960", §Implementation); Δ and ranges scale with the width actually used."""
PAPER_DELTAS_PX = (-16.0, 0.0, 16.0, 24.0, 32.0)
"""The paper's ZDP shifts Δ in px at REFERENCE_WIDTH_PX (its SceneFlow/Blender renders, the ZDPShift benchmark
and signed training: "Δ ∈ {-16, 0, +16, +24, +32}")."""
SEARCH_RANGE_PX = (-128.0, 384.0)
"""The paper's inference bound on d at REFERENCE_WIDTH_PX ("bounded to [-128, +384] at a fixed width of 960 px")."""
BEHIND_THRESHOLD_PX = -0.5
"""A pixel is behind the screen when d < -0.5 px at the matching width ("the threshold used for the benchmark's
negative-pixel share"; docs/science.md §4)."""
REPOSITION_PCT = 2.9
"""The fixed shift of the "re-position, match one-sided, subtract" baseline, %W: 1° of parallax at three screen
heights on 16:9, the 3DC comfort budget ("2.9 % of image width"; docs/science.md §3-§4)."""


def delta_at_width_px(delta_px_at_reference: float, width_px: int) -> int:
    """A Δ stated at REFERENCE_WIDTH_PX, in whole px of an image ``width_px`` wide (whole px: exact shifts)."""
    return int(round(delta_px_at_reference * width_px / REFERENCE_WIDTH_PX))


# ---- analysis defaults (AnalysisSettings and the CLI options that set it) ---------------------------
DISPLAY = "tv-65"
"""Display preset analysed for (`comfort displays`)."""
BUDGET = "sky"
"""Comfort budget rule (`comfort budgets`)."""
LAYOUT = "auto"
"""Input packing: container metadata, else the halves compared."""
ANALYSIS_FPS = 2.0
"""Frames per second of video that are matched (every frame still goes through the cut detector)."""
SAMPLING = "adaptive"
"""Frames due for matching in a still stretch hold the last matched frame's measures (analysis/sampling.py)."""
MATCHING_WIDTH_PX = 640
"""Width each eye is scaled to for matching, px: a third of 960 px's SGBM work (cost ~ width³), the median
p1/p99 error on the ground-truth clips still <= 0.05 %W (docs/benchmarks.md; benchmarks/results/matching_width.md)."""
CUT_THRESHOLD = 27.0
"""PySceneDetect ContentDetector threshold (its own default)."""
MAX_JUMP_PCT = 2.0
"""Median-disparity change at a cut, %W, above which a shot is flagged."""


# ---- subtitles in depth (subtitling/placement.py) -------------------------------------------------------
SUBTITLE_MARGIN_PCT = 0.3
"""House default: how far (%W) a placed cue sits in front of the picture's front-most disparity in its box (about
6 px of total parallax on a 1920 px wide eye: in front of what it covers, with room for the matcher's error)."""
MAX_CUE_JUMP_PCT = 0.5
"""House default: the largest depth change (%W) between cues less than 0.5 s apart, unless the picture forces more."""
