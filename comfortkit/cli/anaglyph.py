"""`comfort anaglyph`: one frame of a stereo video as an anaglyph PNG (no shift)."""

from __future__ import annotations

from pathlib import Path

import typer

from comfortkit.choices import lookup
from comfortkit.cli.options import INPUT, OUTPUTS, LayoutOption, RightOption, SwapEyesOption
from comfortkit.errors import UserError
from comfortkit.render.anaglyph_methods import METHODS
from comfortkit.runtime.console import console

METHOD_HELP = "\n\n".join(
    ["Anaglyph method, one of:", *(f"{name}: {method.description}." for name, method in METHODS.items())]
)
"""One paragraph, so one line in `--help`, per method."""


def anaglyph(
    input: Path = typer.Argument(
        ..., metavar="FILE", help="Stereo video (the left eye's file with --right).", show_default=False
    ),
    layout: str = LayoutOption,
    right: Path | None = RightOption,
    swap_eyes: bool = SwapEyesOption,
    frame: int = typer.Option(0, "--frame", help="Frame number (0-based).", rich_help_panel=INPUT),
    output: Path | None = typer.Option(
        None,
        "--output",
        "-o",
        metavar="FILE",
        help="PNG to write (default: <stem>.frame<N>.<method>.png).",
        rich_help_panel=OUTPUTS,
    ),
    method: str = typer.Option("dubois", "--method", metavar="NAME", help=METHOD_HELP, rich_help_panel=OUTPUTS),
    overwrite: bool = typer.Option(
        False, "--overwrite", help="Replace an existing output file.", rich_help_panel=OUTPUTS
    ),
) -> None:
    """Write one frame as a red/cyan (or other) anaglyph at the per-eye unsqueezed size."""
    import cv2  # with the decoder and the anaglyph matrices: loaded only when the command runs

    from comfortkit.io.open import open_stereo
    from comfortkit.io.video import DecodeLog
    from comfortkit.render.anaglyph import anaglyph as make_anaglyph
    from comfortkit.runtime.writing import atomic_path, refuse_input_as_output

    lookup(METHODS, method, "anaglyph method")
    if frame < 0:
        raise UserError(f"--frame must be 0 or more, not {frame}.")
    source = open_stereo(input, layout, right, swap_eyes)
    target = output or Path(f"{input.stem}.frame{frame}.{method}.png")
    if target.suffix.lower() != ".png":
        raise UserError(f"The output '{target}' must be a .png file.")
    refuse_input_as_output(target, source.input_paths, "-o")
    if target.exists() and not overwrite:
        raise UserError(f"The output '{target}' exists; pass --overwrite to replace it.")
    for decoded in source.frames(DecodeLog()):
        if decoded.index == frame:
            picture = make_anaglyph(*source.views_rgb(decoded), method)
            with atomic_path(target) as temporary:
                if not cv2.imwrite(str(temporary), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR)):
                    raise UserError(f"Could not write '{target}'.")
            console.print(f"Wrote {target} ({picture.shape[1]}x{picture.shape[0]} px, {method})")
            return
        if decoded.index > frame:
            break
    raise UserError(f"Frame {frame} is not in '{input}' (it has about {source.info.frame_count} frames).")
