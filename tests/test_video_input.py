"""Video input: layout detection, container metadata, mono refusal, broken streams, two files."""

from __future__ import annotations

from pathlib import Path

import av
import numpy as np
import pytest

from comfortkit.errors import UserError
from comfortkit.io.layout import LAYOUTS, PACKINGS
from comfortkit.io.video import DecodeLog, open_stereo
from comfortkit.synth import ShotSpec, generate_clip, shipped_pair

SHORT = [ShotSpec("venus", 8, 10.0)]


@pytest.mark.parametrize("layout", PACKINGS)
def test_packing_is_detected_with_full_or_half_size(tmp_path, layout):
    eye = (480, 270)
    clip = generate_clip(tmp_path / f"{layout}.mp4", SHORT, eye_width_px=eye[0], eye_height_px=eye[1], layout=layout)
    source = open_stereo(clip.path)
    assert source.layout.name == layout
    assert (source.eye_width_px, source.eye_height_px) == eye
    assert source.layout_reason.startswith("detected")


def test_real_top_bottom_360_clip_is_read_from_its_stereo3d_metadata(congo_tb):
    source = open_stereo(congo_tb)
    assert source.layout.rows == 2 and source.layout.columns == 1
    assert "metadata" in source.layout_reason
    assert source.eye_width_px == 1920


def test_real_top_bottom_clip_is_also_detected_from_its_pixels(congo_tb):
    from comfortkit.io.video import _halves_scores, probe

    side_by_side, top_bottom = _halves_scores(probe(congo_tb))
    assert top_bottom > 0.9 > side_by_side


def _write_mono(path: Path, frames: int = 8) -> Path:
    left = shipped_pair("teddy").left[:360, :448]
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx264", rate=24)
        stream.width, stream.height, stream.pix_fmt = left.shape[1], left.shape[0], "yuv420p"
        for i in range(frames):
            for packet in stream.encode(av.VideoFrame.from_ndarray(np.roll(left, i, axis=1).copy(), format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    return path


def test_mono_video_is_refused_with_a_clear_sentence(tmp_path):
    with pytest.raises(UserError, match="mono"):
        open_stereo(_write_mono(tmp_path / "mono.mp4"))


def test_a_file_that_is_not_a_video_is_refused(tmp_path):
    bogus = tmp_path / "notes.mp4"
    bogus.write_text("this is not a video\n" * 20)
    with pytest.raises(UserError, match="not a video"):
        open_stereo(bogus)


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(UserError, match="does not exist"):
        open_stereo(tmp_path / "nowhere.mp4")


def test_a_gap_in_a_broken_stream_is_reported_and_the_rest_kept(tmp_path):
    clip = generate_clip(tmp_path / "whole.ts", [ShotSpec("venus", 48, 10.0)], eye_width_px=320, eye_height_px=180)
    data = clip.path.read_bytes()
    packet = 188  # MPEG-TS packets: cut on their boundaries so the demuxer resyncs
    first_cut, second_cut = (len(data) // 3) // packet * packet, (2 * len(data) // 3) // packet * packet
    broken = tmp_path / "broken.ts"
    broken.write_bytes(data[:first_cut] + data[second_cut:])
    source = open_stereo(broken, layout="hsbs")
    log = DecodeLog()
    indices = [f.index for f in source.frames(log)]
    assert 10 < len(indices) < 48
    assert indices == sorted(set(indices))
    assert log.missing_frames, "the frames cut out must be reported as missing"
    missing = {i for first, last in log.missing_frames for i in range(first, last + 1)}
    assert not missing & set(indices)
    assert missing | set(indices) == set(range(indices[-1] + 1)), "every index is either decoded or reported missing"
    assert indices[-1] == 47, "frames after the gap are kept"


def test_two_files_are_paired_by_frame_index(tmp_path):
    pair_left = generate_clip(tmp_path / "a.mp4", SHORT, eye_width_px=320, eye_height_px=180, layout="sbs")
    source = open_stereo(pair_left.path, right=pair_left.path)
    assert source.layout.name == "two-files"
    frames = list(source.frames(DecodeLog()))
    assert [f.index for f in frames] == list(range(8))
    left, right = source.views_rgb(frames[0], 160)
    assert left.shape == right.shape == (45, 160, 3)  # each file is one 640x180 eye here


def test_swap_eyes_exchanges_the_views(tmp_path):
    clip = generate_clip(tmp_path / "s.mp4", SHORT, eye_width_px=320, eye_height_px=180, layout="sbs")
    normal, swapped = open_stereo(clip.path), open_stereo(clip.path, swap_eyes=True)
    first = next(normal.frames(DecodeLog()))
    l1, r1 = normal.views_rgb(first)
    l2, r2 = swapped.views_rgb(first)
    np.testing.assert_array_equal(l1, r2)
    np.testing.assert_array_equal(r1, l2)


@pytest.mark.parametrize("name", PACKINGS)
def test_frame_size_inverts_eye_size_and_pack_inverts_split(name):
    layout = LAYOUTS[name]
    frame = layout.frame_size(960, 540)
    assert layout.eye_size(*frame) == (960, 540)
    stored = layout.stored_eye_size(*frame)
    assert (stored[0] < 960 or stored[1] < 540) == layout.squeezed  # half packings store squeezed eyes
    rng = np.random.default_rng(1)
    first, second = (rng.integers(0, 256, (stored[1], stored[0], 3), dtype=np.uint8) for _ in range(2))
    packed = layout.pack(first, second)
    assert packed.shape[:2] == (frame[1], frame[0])
    for view, original in zip(layout.split(packed), (first, second)):
        np.testing.assert_array_equal(view, original)
