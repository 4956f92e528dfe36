"""Display geometry: disparity in px <-> %W <-> on-screen metres <-> parallax angle <-> depth.

Conventions (docs/science.md §1-2): disparity ``d = x_L - x_R`` in px at the per-eye,
unsqueezed width ``N``; ``d > 0`` is in front of the screen. ``%W = 100 d / N``.
On-screen separation ``p = d S / N`` (m, + = crossed, in front).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from comfortkit.choices import lookup
from comfortkit.errors import UserError

DEFAULT_EYE_SEPARATION_M = 0.063
"""Adult mean inter-pupillary distance (Dodgson 2004, 'Variation and extrema of human IPD')."""


def screen_width_m_from_diagonal_in(diagonal_in: float, aspect_w: float = 16.0, aspect_h: float = 9.0) -> float:
    """Width (m) of a screen with the given diagonal (inches) and aspect ratio.

    >>> round(screen_width_m_from_diagonal_in(46.0), 3)
    1.018
    """
    return diagonal_in * 0.0254 * aspect_w / math.hypot(aspect_w, aspect_h)


@dataclass(frozen=True)
class Display:
    """A viewing set-up: screen width (m), viewing distance (m), eye separation (m)."""

    name: str
    screen_width_m: float
    viewing_distance_m: float
    eye_separation_m: float = DEFAULT_EYE_SEPARATION_M

    def __post_init__(self) -> None:
        for label, value, low, high in (
            ("screen width", self.screen_width_m, 0.02, 100.0),
            ("viewing distance", self.viewing_distance_m, 0.05, 200.0),
            ("eye separation", self.eye_separation_m, 0.03, 0.09),
        ):
            if not (math.isfinite(value) and low <= value <= high):
                raise UserError(
                    f"The {label} of display '{self.name}' is {value:g} m, outside the sensible "
                    f"range {low:g}-{high:g} m; check the units (metres)."
                )

    # ---- unit conversions -------------------------------------------------------------
    def pct_to_m(self, disparity_pct: npt.ArrayLike) -> np.ndarray:
        """On-screen separation (m) of a disparity in %W."""
        return np.asarray(disparity_pct, dtype=np.float64) / 100.0 * self.screen_width_m

    def m_to_pct(self, separation_m: npt.ArrayLike) -> np.ndarray:
        """Disparity (%W) of an on-screen separation (m)."""
        return np.asarray(separation_m, dtype=np.float64) / self.screen_width_m * 100.0

    def parallax_angle_deg(self, disparity_pct: npt.ArrayLike) -> np.ndarray:
        """Parallax (disparity) angle ``η = θ - θ_s`` in degrees, + = in front (docs/science.md §2).

        ``θ = 2 atan((e + p) / 2V)``, ``θ_s = 2 atan(e / 2V)``.
        """
        p = self.pct_to_m(disparity_pct)
        e, v = self.eye_separation_m, self.viewing_distance_m
        return np.degrees(2.0 * np.arctan((e + p) / (2.0 * v)) - 2.0 * math.atan(e / (2.0 * v)))

    def pct_from_parallax_angle_deg(self, angle_deg: npt.ArrayLike) -> np.ndarray:
        """Inverse of :meth:`parallax_angle_deg`: the disparity (%W) seen at that angle."""
        e, v = self.eye_separation_m, self.viewing_distance_m
        theta = np.radians(np.asarray(angle_deg, dtype=np.float64)) + 2.0 * math.atan(e / (2.0 * v))
        return self.m_to_pct(2.0 * v * np.tan(theta / 2.0) - e)

    def perceived_distance_m(self, disparity_pct: npt.ArrayLike) -> np.ndarray:
        """Distance from the viewer (m) of a point: ``Z = V e / (e + p)``; inf at or past divergence."""
        p = self.pct_to_m(disparity_pct)
        e = self.eye_separation_m
        with np.errstate(divide="ignore"):
            return np.where(e + p > 0, self.viewing_distance_m * e / np.maximum(e + p, 1e-12), np.inf)

    def pct_from_perceived_distance_m(self, distance_m: npt.ArrayLike) -> np.ndarray:
        """Disparity (%W) that puts a point at distance Z (m): ``p = e (V/Z - 1)``."""
        z = np.asarray(distance_m, dtype=np.float64)
        return self.m_to_pct(self.eye_separation_m * (self.viewing_distance_m / z - 1.0))

    @property
    def divergence_pct(self) -> float:
        """Behind-screen disparity magnitude (%W) at which the eyes must diverge: ``p = -e``."""
        return float(self.m_to_pct(self.eye_separation_m))

    def describe(self) -> str:
        return (
            f"{self.name}: {self.screen_width_m:.3f} m wide at {self.viewing_distance_m:.2f} m, "
            f"eyes {self.eye_separation_m * 1000:.0f} mm apart"
        )


def pct_to_px(disparity_pct: npt.ArrayLike, width_px: int) -> np.ndarray:
    """Disparity in px at ``width_px`` from %W."""
    return np.asarray(disparity_pct, dtype=np.float64) * width_px / 100.0


def px_to_pct(disparity_px: npt.ArrayLike, width_px: int) -> np.ndarray:
    """Disparity in %W from px at ``width_px``."""
    return np.asarray(disparity_px, dtype=np.float64) * 100.0 / width_px


PROJECTIONS = ("rectilinear", "equirectangular")
"""Content projections a headset can be judged for: a flat (pinhole) image, or degrees per pixel."""

HEADSET_FOCAL_DISTANCE_M = 1.5
"""Assumed focal (accommodation) distance of a headset's optics, in m. Most makers do not publish it
(reported values are about 1.3-2 m); override it with --viewing-distance-m."""


@dataclass(frozen=True)
class ContentFieldOfView:
    """What the file says one eye's image covers: its projection and horizontal field of view (deg)."""

    projection: str
    hfov_deg: float
    origin: str
    latitude_range_deg: tuple[float, float] | None = None
    """Equirectangular: latitude (deg) of the top and bottom edges of the image."""

    def __post_init__(self) -> None:
        if self.projection not in PROJECTIONS:
            raise UserError(
                f"Projection '{self.projection}' cannot be judged; comfortkit handles {' and '.join(PROJECTIONS)}."
            )
        possible = 0.0 < self.hfov_deg < 180.0 if self.projection == "rectilinear" else 0.0 < self.hfov_deg <= 360.0
        if not (math.isfinite(self.hfov_deg) and possible):
            raise UserError(f"A {self.projection} field of view of {self.hfov_deg:g}° ({self.origin}) is impossible.")


@dataclass(frozen=True)
class HeadsetDisplay(Display):
    """A headset: each eye sees its own image through optics focused at ``viewing_distance_m`` (the focal distance).

    Disparity is judged as the angle it subtends at the eye, from the content's field of view:

    - rectilinear (spatial video, hfov H): column ``x`` (px from the centre of an N px image) is seen
      at ``atan(x / f)`` with ``f = (N/2) / tan(H/2)``; a disparity ``d`` centred on the optical axis
      subtends ``η = 2 atan(d / 2f) = 2 atan((%W/100) tan(H/2))``, exactly. The same ``d`` off-centre
      subtends less, so the centre is the worst case and that is what is reported.
    - equirectangular (VR180/360): ``η = d * H / N`` (degrees per pixel, exact by construction).

    Zero disparity is taken to lie at the focal distance (the screen plane of every display here);
    vergence ``θ = 2 atan(e / 2F) + η`` gives perceived distance ``Z = e / (2 tan(θ/2))`` for
    Shibata's zone of comfort and divergence at ``θ <= 0``. ``screen_width_m`` is the width the
    image spans at the focal distance (tangent plane, or arc for equirectangular): informational.
    """

    hfov_deg: float | None = None
    projection: str | None = None

    def for_content(self, field_of_view: ContentFieldOfView | None, source_name: str) -> HeadsetDisplay:
        """This headset bound to the content's field of view; a UserError when the content carries none."""
        if field_of_view is None:
            raise UserError(
                f"--display headset judges disparity from the content's field of view, and '{source_name}' "
                "carries none (no spatial-video hfov, no spherical projection); choose a screen display."
            )
        if field_of_view.projection == "rectilinear":
            width = 2.0 * self.viewing_distance_m * math.tan(math.radians(field_of_view.hfov_deg) / 2.0)
        else:
            width = self.viewing_distance_m * math.radians(field_of_view.hfov_deg)
        return replace(self, screen_width_m=width, hfov_deg=field_of_view.hfov_deg, projection=field_of_view.projection)

    def _bound_hfov_rad(self) -> float:
        if self.hfov_deg is None:
            raise UserError(
                "The headset display has no field of view yet: it is taken from the content when a video is analysed."
            )
        return math.radians(self.hfov_deg)

    def parallax_angle_deg(self, disparity_pct: npt.ArrayLike) -> np.ndarray:
        """Angular disparity η (deg, + = in front) of a disparity in %W, at the image centre (see class docstring)."""
        h = self._bound_hfov_rad()
        fraction = np.asarray(disparity_pct, dtype=np.float64) / 100.0
        if self.projection == "equirectangular":
            return np.degrees(fraction * h)
        return np.degrees(2.0 * np.arctan(fraction * math.tan(h / 2.0)))

    def pct_from_parallax_angle_deg(self, angle_deg: npt.ArrayLike) -> np.ndarray:
        """Inverse of :meth:`parallax_angle_deg`."""
        h = self._bound_hfov_rad()
        eta = np.radians(np.asarray(angle_deg, dtype=np.float64))
        if self.projection == "equirectangular":
            return 100.0 * eta / h
        return 100.0 * np.tan(eta / 2.0) / math.tan(h / 2.0)

    @property
    def _focal_vergence_rad(self) -> float:
        return 2.0 * math.atan(self.eye_separation_m / (2.0 * self.viewing_distance_m))

    def perceived_distance_m(self, disparity_pct: npt.ArrayLike) -> np.ndarray:
        """Distance (m) at which the eyes converge: ``Z = e / (2 tan(θ/2))``, ``θ = θ_F + η``; inf at or past
        divergence.
        """
        theta = self._focal_vergence_rad + np.radians(self.parallax_angle_deg(disparity_pct))
        with np.errstate(divide="ignore"):
            return np.where(theta > 0, self.eye_separation_m / (2.0 * np.tan(np.maximum(theta, 1e-12) / 2.0)), np.inf)

    def pct_from_perceived_distance_m(self, distance_m: npt.ArrayLike) -> np.ndarray:
        """Disparity (%W) that makes the eyes converge at distance Z (m)."""
        theta = 2.0 * np.arctan(self.eye_separation_m / (2.0 * np.asarray(distance_m, dtype=np.float64)))
        return self.pct_from_parallax_angle_deg(np.degrees(theta - self._focal_vergence_rad))

    @property
    def divergence_pct(self) -> float:
        """Behind-screen disparity magnitude (%W) at which the lines of sight become parallel (θ = 0)."""
        return -float(self.pct_from_parallax_angle_deg(-math.degrees(self._focal_vergence_rad)))

    def describe(self) -> str:
        view = (
            "field of view from the content"
            if self.hfov_deg is None
            else f"{self.projection} {self.hfov_deg:.1f}° per eye"
        )
        return (
            f"{self.name}: {view}, focal distance {self.viewing_distance_m:.2f} m, "
            f"eyes {self.eye_separation_m * 1000:.0f} mm apart"
        )


def _preset(name: str, diagonal_in: float, viewing_distance_m: float) -> Display:
    return Display(name, screen_width_m_from_diagonal_in(diagonal_in), viewing_distance_m)


DISPLAY_PRESETS: dict[str, Display] = {
    d.name: d
    for d in (
        Display("cinema", 12.0, 15.0),
        _preset("tv-65", 65.0, 2.5),
        _preset("tv-55", 55.0, 2.2),
        _preset("monitor-27", 27.0, 0.7),
        _preset("laptop-15", 15.6, 0.5),
        _preset("phone-6", 6.1, 0.3),
        HeadsetDisplay("headset", 2.0 * HEADSET_FOCAL_DISTANCE_M, HEADSET_FOCAL_DISTANCE_M),
    )
}
"""Shipped displays: 16:9 screens at typical distances (about 3 screen heights for TVs), and a headset
judged in degrees from the content's own field of view."""


def display_from_options(
    preset: str | None,
    screen_width_m: float | None = None,
    viewing_distance_m: float | None = None,
    eye_separation_m: float | None = None,
) -> Display:
    """A preset, optionally with any of its numbers overridden; 'custom' when no preset is named."""
    if preset is None:
        if screen_width_m is None or viewing_distance_m is None:
            raise UserError(
                "Name a display preset (see `comfort displays`) or give both --screen-width-m and --viewing-distance-m."
            )
        return Display("custom", screen_width_m, viewing_distance_m, eye_separation_m or DEFAULT_EYE_SEPARATION_M)
    base = lookup(DISPLAY_PRESETS, preset, "display")
    if isinstance(base, HeadsetDisplay) and screen_width_m is not None:
        raise UserError(
            "--screen-width-m does not apply to the headset display: its image spans the content's field of view."
        )
    return replace(
        base,
        name=base.name
        if screen_width_m is None and viewing_distance_m is None and eye_separation_m is None
        else f"{base.name} (custom)",
        screen_width_m=screen_width_m if screen_width_m is not None else base.screen_width_m,
        viewing_distance_m=viewing_distance_m if viewing_distance_m is not None else base.viewing_distance_m,
        eye_separation_m=eye_separation_m if eye_separation_m is not None else base.eye_separation_m,
    )
