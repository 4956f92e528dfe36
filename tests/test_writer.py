"""What `comfort reposition` writes for players: 10-bit samples and colour tags kept, stereo packing tagged."""

from __future__ import annotations

import json
from pathlib import Path

import av
import numpy as np
import pytest
from conftest import assert_one_sentence, comfort, shared_data

from comfortkit.groundtruth.synth import ShotSpec, generate_clip

EYE_W, EYE_H = 320, 180
HDR_TAGS = dict(color_primaries=9, color_trc=16, colorspace=9, color_range=1)
"""BT.2020 primaries, SMPTE ST 2084 (PQ) transfer, BT.2020 non-constant-luminance matrix, limited range."""


@pytest.fixture(scope="module")
def sbs_clip(tmp_path_factory):
    """A 12-frame full-SBS H.264 clip, 320x180 per eye, one still shot."""
    return generate_clip(
        tmp_path_factory.mktemp("sbs") / "still_sbs.mp4",
        [ShotSpec("tsukuba", 12, 10.0)],
        eye_width_px=EYE_W,
        eye_height_px=EYE_H,
        layout="sbs",
    )


def main10_copy(clip: Path, target: Path) -> Path:
    """``clip`` re-encoded as HEVC Main10 (libx265, yuv420p10le) tagged BT.2020/PQ, limited range.

    A smooth ramp of under one 8-bit level (0..255 in 16-bit units, down the rows) is added so the
    luma holds more than 256 distinct levels, which an 8-bit path could not keep.
    """
    ramp = np.linspace(0, 255, EYE_H, dtype=np.float64)[:, None, None]
    with av.open(str(clip)) as source, av.open(str(target), "w") as container:
        stream = container.add_stream("libx265", rate=24)
        stream.width, stream.height, stream.pix_fmt = 2 * EYE_W, EYE_H, "yuv420p10le"
        stream.options = {"crf": "10", "preset": "veryfast", "x265-params": "log-level=error"}
        for name, value in HDR_TAGS.items():
            setattr(stream.codec_context, name, value)
        for index, frame in enumerate(source.decode(video=0)):
            rgb16 = np.clip(frame.to_ndarray(format="rgb24").astype(np.float64) * 257 + ramp, 0, 65535).astype(
                np.uint16
            )
            deep = av.VideoFrame.from_ndarray(rgb16, format="rgb48le")
            for name, value in HDR_TAGS.items():
                setattr(deep, name, value)
            deep = deep.reformat(format="yuv420p10le", dst_colorspace=9, dst_color_range=1)
            deep.pts = index
            container.mux(stream.encode(deep))
        container.mux(stream.encode())
    return target


def luma_and_tags(path: Path) -> tuple[np.ndarray, dict, str]:
    """The first frame's 16-bit luma plane, the stream's colour tags and its pixel format."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        frame = next(container.decode(stream))
        plane = frame.planes[0]
        luma = np.frombuffer(plane, np.uint16).reshape(plane.height, -1)[:, : plane.width]
        tags = {name: int(getattr(stream.codec_context, name)) for name in HDR_TAGS}
        return luma.copy(), tags, stream.codec_context.pix_fmt


@pytest.fixture(scope="module")
def main10_clip(sbs_clip, tmp_path_factory) -> Path:
    return main10_copy(sbs_clip.path, tmp_path_factory.mktemp("main10") / "hdr_sbs.mkv")


@pytest.mark.slow  # a whole 10-bit re-render
def test_main10_input_repositions_to_10_bits_with_its_colour_tags(main10_clip, tmp_path, cache_dir):
    clip = main10_clip
    luma_in, tags_in, _ = luma_and_tags(clip)
    assert tags_in == HDR_TAGS and len(np.unique(luma_in)) > 256
    out = tmp_path / "moved"
    result = comfort(
        "reposition",
        str(clip),
        "-o",
        str(out),
        "--layout",
        "sbs",
        "--width",
        str(EYE_W),
        "--preset",
        "veryfast",
        cache=cache_dir,
    )
    assert result.returncode == 0, result.stderr
    luma_out, tags_out, pix_fmt = luma_and_tags(out / "hdr_sbs.sbs.mkv")
    assert pix_fmt == "yuv420p10le" and tags_out == HDR_TAGS
    levels_in, levels_out = len(np.unique(luma_in)), len(np.unique(luma_out))
    assert levels_out > 256 and levels_out >= 0.8 * levels_in, (levels_in, levels_out)
    core = np.s_[8:-8, 40 : EYE_W - 40]  # away from the shifted-in black edges
    # same matrix and range on the way in and out: no level shift (a range or depth slip moves it by 10 %+)
    assert abs(float(luma_out[core].mean()) - float(luma_in[core].mean())) < 0.02 * float(luma_in[core].mean())
    assert (out / "hdr_sbs.anaglyph.mkv").is_file()


def test_an_encoder_without_10_bits_is_refused_for_main10_input_before_decoding(main10_clip, tmp_path, cache_dir):
    out = tmp_path / "moved"
    result = comfort(
        "reposition", str(main10_clip), "-o", str(out), "--layout", "sbs", "--codec", "mpeg4", cache=cache_dir
    )
    assert_one_sentence(result, "cannot write yuv420p10le", before_decoding=True)
    assert not out.exists()


@pytest.mark.slow  # a whole re-render per container
@pytest.mark.parametrize(
    "container, out_layout, origin",
    [
        ("mkv", "sbs", "stereo_mode=left_right"),
        ("mp4", "sbs", "Stereo3D side data"),
        ("mp4", "tab", "Stereo3D side data"),
    ],
)
def test_repositioned_output_is_recognised_as_stereo_from_its_metadata(
    sbs_clip, tmp_path, cache_dir, container, out_layout, origin
):
    out = tmp_path / "moved"
    result = comfort(
        "reposition",
        str(sbs_clip.path),
        "-o",
        str(out),
        "--layout",
        "sbs",
        "--out-layout",
        out_layout,
        "--container",
        container,
        "--anaglyph",
        "none",
        "--width",
        str(EYE_W),
        "--preset",
        "veryfast",
        cache=cache_dir,
    )
    assert result.returncode == 0, result.stderr
    report = tmp_path / "report"
    result = comfort(
        "analyze",
        str(out / f"still_sbs.sbs.{container}"),
        "-o",
        str(report),
        "--layout",
        "auto",
        "--width",
        str(EYE_W),
        cache=cache_dir,
    )
    assert result.returncode == 0, result.stderr
    layout = json.loads((report / "summary.json").read_text())["layout"]
    assert layout["name"] == out_layout and layout["how"].startswith(f"container metadata ({origin}")


def first_frames(path: Path, target: Path, frames: int) -> Path:
    """The first ``frames`` video packets of ``path`` copied (no re-encode) with the stream's side data."""
    with av.open(str(path)) as source, av.open(str(target), "w", options={"strict": "unofficial"}) as container:
        stream = container.add_stream_from_template(source.streams.video[0])
        for count, packet in enumerate(source.demux(source.streams.video[0])):
            if count == frames or packet.dts is None:
                break
            packet.stream = stream
            container.mux(packet)
    return target


def spherical_side_data(path: Path) -> dict:
    """The first frame's spherical mapping and Stereo3D side data, as bytes."""
    with av.open(str(path)) as container:
        frame = next(container.decode(video=0))
        return {
            kind.name: bytes(frame.side_data.get(kind))
            for kind in (av.sidedata.sidedata.Type.SPHERICAL, av.sidedata.sidedata.Type.STEREO3D)
            if frame.side_data.get(kind) is not None
        }


@pytest.mark.slow  # the whole real 360 clip re-rendered
def test_vr_input_keeps_its_spherical_metadata_in_its_own_packing(congo_tb, tmp_path, cache_dir):
    clip = first_frames(congo_tb, tmp_path / "congo.mp4", 12)
    before = spherical_side_data(clip)
    assert set(before) == {"SPHERICAL", "STEREO3D"}
    kept, flat = tmp_path / "kept", tmp_path / "flat"
    for out, extra in ((kept, []), (flat, ["--out-layout", "sbs"])):
        result = comfort(
            "reposition",
            str(clip),
            "-o",
            str(out),
            "--width",
            "480",
            "--anaglyph",
            "none",
            "--preset",
            "ultrafast",
            *extra,
            cache=cache_dir,
        )
        assert result.returncode == 0, result.stderr
    after = spherical_side_data(kept / "congo.sbs.mp4")
    assert after["SPHERICAL"] == before["SPHERICAL"] and b"sv3d" in (kept / "congo.sbs.mp4").read_bytes()
    assert after["STEREO3D"][:4] == (2).to_bytes(4, "little")  # AV_STEREO3D_TOPBOTTOM, as the input's packing
    assert "metadata is not kept" in " ".join(result.stderr.split())  # the second run changed the packing
    assert "SPHERICAL" not in spherical_side_data(flat / "congo.sbs.mp4")


@pytest.mark.slow  # a whole re-render of the spatial video
def test_spatial_video_is_written_full_side_by_side_and_tagged(tmp_path, cache_dir):
    clip = shared_data("video", "mvhevc_spatial_160x120.mp4")  # two 160x120 HEVC layers
    out = tmp_path / "moved"
    result = comfort(
        "reposition", str(clip), "-o", str(out), "--anaglyph", "none", "--preset", "ultrafast", cache=cache_dir
    )
    assert result.returncode == 0, result.stderr
    written = out / "mvhevc_spatial_160x120.sbs.mp4"
    with av.open(str(written)) as container:
        assert (container.streams.video[0].width, container.streams.video[0].height) == (
            320,
            120,
        )  # each eye at full width
    report = tmp_path / "report"
    assert comfort("analyze", str(written), "-o", str(report), cache=cache_dir).returncode == 0
    layout = json.loads((report / "summary.json").read_text())["layout"]
    assert layout["name"] == "sbs" and layout["how"] == "container metadata (Stereo3D side data)"
