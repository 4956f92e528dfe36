"""Video input: layout detection, container metadata, mono refusal, broken streams, stream-copy cuts, two files."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import av
import numpy as np
import pytest

from comfortkit.analysis.segment_plan import plan_segments
from comfortkit.errors import UserError
from comfortkit.groundtruth.synth import ShotSpec, generate_clip, shipped_pair
from comfortkit.io.layout import LAYOUTS, PACKINGS
from comfortkit.io.open import open_stereo
from comfortkit.io.video import DecodeLog, decode_frames, probe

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
    from comfortkit.io.layout_detection import halves_scores
    from comfortkit.io.video import probe

    side_by_side, top_bottom = halves_scores(probe(congo_tb))
    assert top_bottom > 0.9 > side_by_side


def test_the_layout_is_detected_from_key_frames_decoded_alone_a_second_apart(tmp_path):
    from comfortkit.io.layout_detection import MIN_KEY_FRAMES, halves_scores, key_frames

    shots = [ShotSpec(name, 20, 10.0) for name in ("venus", "teddy", "tsukuba", "venus", "teddy")]
    clip = generate_clip(tmp_path / "cuts.mp4", shots, eye_width_px=480, eye_height_px=270, layout="hsbs")
    info = probe(clip.path)
    frames = list(key_frames(info))
    times_s = [float(frame.time) for frame in frames]
    assert len(frames) >= MIN_KEY_FRAMES and all(frame.key_frame for frame in frames)
    assert all(later - earlier >= 1.0 for earlier, later in zip(times_s, times_s[1:]))
    assert len(frames) < info.frame_count / 2  # not every frame: only key frames came out of the decoder
    side_by_side, top_bottom = halves_scores(info)
    assert side_by_side > 0.9 > top_bottom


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


def stream_copy_cut(film: Path, cut: Path, start_s: Fraction, end_s: Fraction) -> Path:
    """What ``ffmpeg -ss START -i FILM -t END-START -c copy CUT`` writes (times in s): the packets from the keyframe
    before ``start_s`` that decode before ``end_s``, shifted so those shown before ``start_s`` are trimmed by the
    edit list."""
    with av.open(str(film)) as source, av.open(str(cut), "w") as target:
        stream = source.streams.video[0]
        copy = target.add_stream_from_template(stream)
        shift = int(start_s / stream.time_base)
        if shift:
            source.seek(shift, stream=stream, backward=True, any_frame=False)
        for packet in source.demux(stream):
            if packet.dts is None or packet.dts * stream.time_base >= end_s:
                continue
            packet.pts, packet.dts, packet.stream = packet.pts - shift, packet.dts - shift, copy
            target.mux(packet)
    return cut


@pytest.mark.parametrize("start_s,end_s", [(0, Fraction(3, 2)), (Fraction(3, 5), Fraction(9, 5))], ids=["-t", "-ss-t"])
def test_a_stream_copy_cut_has_no_missing_frames(tmp_path, start_s, end_s):
    film = generate_clip(
        tmp_path / "film.mp4",
        [ShotSpec("venus", 24, 10.0), ShotSpec("teddy", 24, 10.0)],
        eye_width_px=320,
        eye_height_px=180,
    )
    cut = stream_copy_cut(film.path, tmp_path / "cut.mp4", start_s, end_s)
    with av.open(str(cut)) as container:
        stream = container.streams.video[0]
        trimmed = sum(entry.is_discard for entry in stream.index_entries)
        shown = [frame.pts for frame in container.decode(stream)]  # what FFmpeg (ffprobe -count_frames) decodes
        times_s = [float((pts - (stream.start_time or 0)) * stream.time_base) for pts in shown]
    steps = np.diff(times_s) * 24
    assert steps.max() > 1.5, "the cut ends mid-GOP: B-frames shown before its last frames are left out"
    assert (trimmed > 0) == (start_s > 0), "frames before the start are in the file, trimmed by the edit list"
    info, log = probe(cut), DecodeLog()
    assert info.frame_count == len(shown)
    decoded = list(decode_frames(info, log))
    assert [d.index for d in decoded] == list(range(len(shown))) and not log.missing_frames and not log.errors
    assert [d.time_s for d in decoded] == pytest.approx(times_s)
    plan = plan_segments(open_stereo(cut, layout="hsbs"), 2)
    assert len(plan) == 2 and sum(segment.frame_count for segment in plan) == len(shown)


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
