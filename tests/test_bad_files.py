"""Broken and unusual files through the installed `comfort` entry point: truncation, variable frame
rate, subtitles and audio mp4 cannot hold, encoder settings, tiny, rotated and mislabelled video,
stale outputs. Refusals are one sentence with exit status 2, before the first frame is decoded."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import av
import numpy as np
import pytest
from conftest import assert_one_sentence, comfort

from comfortkit.groundtruth.synth import ShotSpec, generate_clip

FAST = ["--width", "320", "--analysis-fps", "6"]
VFR_STEPS_MS = [40, 40, 100, 40, 60]
"""Irregular frame durations of the variable-frame-rate test file (ms), repeated."""


def ffmpeg() -> str:
    return pytest.importorskip("imageio_ffmpeg").get_ffmpeg_exe()


def rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    """24 frames of half-SBS, 320x180 per eye."""
    return generate_clip(
        tmp_path_factory.mktemp("bad") / "clip.mp4", [ShotSpec("venus", 24, 10.0)], eye_width_px=320, eye_height_px=180
    )


def vfr_copy(source: Path, target: Path, fmt: str) -> list[float]:
    """``source``'s frames re-encoded with irregular timestamps (VFR_STEPS_MS); returns their times (s)."""
    times, pts = [], 0
    with av.open(str(source)) as src, av.open(str(target), "w", format=fmt) as out:
        stream = out.add_stream("libx264", rate=24)
        first = src.streams.video[0].codec_context
        stream.width, stream.height, stream.pix_fmt = first.width, first.height, "yuv420p"
        stream.time_base = stream.codec_context.time_base = Fraction(1, 1000)
        stream.options = {"crf": "16", "preset": "veryfast"}
        for i, frame in enumerate(src.decode(video=0)):
            picture = av.VideoFrame.from_ndarray(frame.to_ndarray(format="rgb24"), format="rgb24")
            picture.pts, picture.time_base = pts, Fraction(1, 1000)
            times.append(pts / 1000)
            pts += VFR_STEPS_MS[i % len(VFR_STEPS_MS)]
            for packet in stream.encode(picture):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    return times


def decoded_times(path: Path) -> list[float]:
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        start = stream.start_time or 0
        return [round(float((f.pts - start) * stream.time_base), 3) for f in container.decode(stream)]


@pytest.fixture(scope="module")
def truncated(tmp_path_factory, congo_tb):
    path = tmp_path_factory.mktemp("truncated") / "congo_half.mp4"
    path.write_bytes(congo_tb.read_bytes()[:1469892])
    return path


@pytest.mark.slow  # analyses and repositions the truncated clip
def test_a_truncated_file_reports_its_missing_tail(truncated, tmp_path, cache_dir):
    out = tmp_path / "o"
    result = comfort("analyze", truncated, "-o", out, "--width", "480", "--analysis-fps", "1", cache=cache_dir)
    assert result.returncode == 0, result.stderr
    text = " ".join(result.stdout.split() + result.stderr.split())
    assert "probably truncated" in text and "frames 135–299 could not be decoded" in text, text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["missing_frames"] == [[135, 299]]
    assert any("300 frames" in e for e in summary["decode_errors"])
    assert summary["video"]["frame_count"] == 135
    assert int(rows(out / "frames.csv")[-1]["frame"]) < 135

    plan = tmp_path / "plan"
    result = comfort(
        "reposition", truncated, "-o", plan, "--dry-run", "--width", "480", "--analysis-fps", "1", cache=cache_dir
    )
    assert result.returncode == 0, result.stderr
    assert "frames 135–299 could not be decoded" in " ".join(result.stdout.split() + result.stderr.split())
    assert len(rows(plan / "zdp.csv")) == 135


@pytest.mark.slow  # a whole analysis and re-render per container
@pytest.mark.parametrize("fmt,suffix", [("mp4", "mp4"), ("matroska", "mkv")])
def test_variable_frame_rate_keeps_its_frames_and_timestamps(clip, tmp_path, cache_dir, fmt, suffix):
    film = tmp_path / f"vfr.{suffix}"
    times = vfr_copy(clip.path, film, fmt)
    out = tmp_path / "o"
    result = comfort("analyze", film, "-o", out, *FAST, cache=cache_dir)
    assert result.returncode == 0, result.stderr
    assert "could not be decoded" not in result.stdout + result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["video"]["frame_count"] == 24 and summary["missing_frames"] == [] and summary["decode_errors"] == []
    for row in rows(out / "frames.csv"):
        assert float(row["time_s"]) == pytest.approx(times[int(row["frame"])], abs=1e-4)

    plan = tmp_path / "plan"
    result = comfort(
        "reposition", film, "-o", plan, *FAST, "--preset", "ultrafast", "--anaglyph", "none", cache=cache_dir
    )
    assert result.returncode == 0, result.stderr
    zdp = rows(plan / "zdp.csv")
    assert [int(r["frame"]) for r in zdp] == list(range(24))
    assert [float(r["time_s"]) for r in zdp] == pytest.approx(times, abs=1e-4)
    assert decoded_times(plan / f"vfr.sbs.{suffix}") == pytest.approx(times, abs=2e-3)


def test_variable_frame_rate_dry_run_keeps_the_timestamps(clip, tmp_path, cache_dir):
    film = tmp_path / "vfr.mp4"
    times = vfr_copy(clip.path, film, "mp4")
    result = comfort("reposition", film, "-o", tmp_path / "plan", "--dry-run", *FAST, cache=cache_dir)
    assert result.returncode == 0, result.stderr
    assert [float(r["time_s"]) for r in rows(tmp_path / "plan" / "zdp.csv")] == pytest.approx(times, abs=1e-4)


@pytest.fixture(scope="module")
def subtitled_mkv(clip, tmp_path_factory):
    """The clip as Matroska with SRT subtitles and PCM audio: two streams mp4 cannot hold as they are."""
    folder = tmp_path_factory.mktemp("mkv")
    srt = folder / "film.srt"
    srt.write_text("1\n00:00:00,100 --> 00:00:00,500\nHello\n\n2\n00:00:00,600 --> 00:00:00,900\nWorld\n")
    film = folder / "film.mkv"
    subprocess.run(
        [
            ffmpeg(),
            "-v",
            "error",
            "-i",
            str(clip.path),
            "-f",
            "lavfi",
            "-i",
            "sine=d=1",
            "-i",
            str(srt),
            "-map",
            "0:v",
            "-map",
            "1:a",
            "-map",
            "2:s",
            "-c:v",
            "copy",
            "-c:a",
            "pcm_s16le",
            "-c:s",
            "srt",
            str(film),
        ],
        check=True,
    )
    return film


def stream_codecs(path: Path) -> list[tuple[str, str]]:
    with av.open(str(path)) as container:
        return [(s.type, s.codec_context.name) for s in container.streams]


def cues(path: Path) -> list[tuple[int, bytes]]:
    with av.open(str(path)) as container:
        return [(p.pts, bytes(p)) for p in container.demux(container.streams.subtitles[0]) if p.dts is not None]


@pytest.mark.slow  # a whole re-render
def test_matroska_with_srt_and_pcm_is_repositioned_into_matroska(subtitled_mkv, tmp_path, cache_dir):
    out = tmp_path / "o"
    result = comfort("reposition", subtitled_mkv, "-o", out, *FAST, "--preset", "ultrafast", cache=cache_dir)
    assert result.returncode == 0, result.stderr
    for name in ("film.sbs.mkv", "film.anaglyph.mkv"):
        assert stream_codecs(out / name) == [("video", "h264"), ("audio", "pcm_s16le"), ("subtitle", "srt")]
        assert cues(out / name) == cues(subtitled_mkv) and any(
            b"World" in payload for _, payload in cues(subtitled_mkv)
        )


@pytest.mark.slow  # several whole runs
def test_subtitles_mp4_cannot_hold_are_refused_up_front_or_dropped(subtitled_mkv, tmp_path, cache_dir):
    out = tmp_path / "o"
    assert_one_sentence(
        comfort("reposition", subtitled_mkv, "-o", out, "--container", "mp4", cache=cache_dir),
        "--container mkv",
        before_decoding=True,
    )
    assert not out.exists()
    result = comfort(
        "reposition",
        subtitled_mkv,
        "-o",
        out,
        *FAST,
        "--preset",
        "ultrafast",
        "--anaglyph",
        "none",
        "--container",
        "mp4",
        "--no-subtitles",
        cache=cache_dir,
    )
    assert result.returncode == 0, result.stderr
    assert "subtitle stream(s) of the input are left out" in " ".join(result.stderr.split() + result.stdout.split())
    assert [kind for kind, _ in stream_codecs(out / "film.sbs.mp4")] == ["video", "audio"]
    assert_one_sentence(
        comfort("reposition", subtitled_mkv, "-o", out, "--container", "avi", cache=cache_dir),
        "--container must be",
        before_decoding=True,
    )


@pytest.mark.parametrize(
    "options,fragment",
    [
        (["--preset", "warp9"], "preset 'warp9'"),
        (["--codec", "aac"], "audio encoder"),
        (["--codec", "mjpeg"], "Encoder 'mjpeg' cannot write"),
        (["--codec", "nosuchcodec"], "not available"),
    ],
)
def test_bad_encoder_settings_are_assert_one_sentence(clip, tmp_path, cache_dir, options, fragment):
    out = tmp_path / "o"
    result = comfort("reposition", clip.path, "-o", out, *options, cache=cache_dir)
    assert_one_sentence(result, fragment, before_decoding=True)
    assert "[error]" not in result.stderr, "an encoder library printed its own error line"
    assert not out.exists()


def test_an_odd_output_size_is_assert_one_sentence(tmp_path, cache_dir):
    odd = generate_clip(
        tmp_path / "odd.mp4", [ShotSpec("venus", 4, 10.0)], eye_width_px=321, eye_height_px=182, layout="sbs"
    )
    assert_one_sentence(
        comfort("reposition", odd.path, "-o", tmp_path / "o", "--layout", "sbs", cache=cache_dir),
        "321x182",
        before_decoding=True,
    )
    assert not (tmp_path / "o").exists()


def test_tiny_video_is_refused(tmp_path, cache_dir):
    tiny = tmp_path / "tiny.mp4"
    with av.open(str(tiny), "w") as container:
        stream = container.add_stream("libx264", rate=24)
        stream.width, stream.height, stream.pix_fmt = 64, 32, "yuv420p"
        for i in range(4):
            for packet in stream.encode(
                av.VideoFrame.from_ndarray(np.full((32, 64, 3), 40 * i, np.uint8), format="rgb24")
            ):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    assert_one_sentence(
        comfort("analyze", tiny, "-o", tmp_path / "o", cache=cache_dir), "128x72 px minimum", before_decoding=True
    )
    assert_one_sentence(
        comfort("analyze", tiny, "-o", tmp_path / "o", "--layout", "hsbs", cache=cache_dir),
        "32x32 px per eye",
        before_decoding=True,
    )
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("name", ["NOTES.txt", "release.nfo"])
def test_a_text_file_is_not_taken_for_a_video(tmp_path, cache_dir, name):
    text = tmp_path / name  # FFmpeg's tty demuxer would draw it as 640x400 frames, whatever its name
    text.write_text("Stereo notes\n" * 400)
    assert_one_sentence(
        comfort("analyze", text, "-o", tmp_path / "o", cache=cache_dir),
        "is a text file, not a video",
        before_decoding=True,
    )
    assert not (tmp_path / "o").exists()


def test_rotated_video_is_refused(clip, tmp_path, cache_dir):
    rotated = tmp_path / "rotated.mp4"
    subprocess.run(
        [ffmpeg(), "-v", "error", "-display_rotation", "90", "-i", str(clip.path), "-c", "copy", str(rotated)],
        check=True,
    )
    assert_one_sentence(
        comfort("analyze", rotated, "-o", tmp_path / "o", cache=cache_dir), "rotated by 90°", before_decoding=True
    )


@pytest.mark.slow  # a whole analysis of the mislabelled copy
def test_a_stereo_mode_that_contradicts_the_pictures_is_said(clip, tmp_path, cache_dir):
    mislabelled = tmp_path / "mislabelled.mkv"
    subprocess.run(
        [
            ffmpeg(),
            "-v",
            "error",
            "-i",
            str(clip.path),
            "-c",
            "copy",
            "-metadata:s:v:0",
            "stereo_mode=top_bottom",
            str(mislabelled),
        ],
        check=True,
    )
    out = tmp_path / "o"
    result = comfort("analyze", mislabelled, "-o", out, *FAST, cache=cache_dir)
    assert result.returncode == 0, result.stderr
    text = " ".join(result.stdout.split() + result.stderr.split())
    assert "pictures disagree" in text and "--layout hsbs" in text, text
    how = json.loads((out / "summary.json").read_text())["layout"]["how"]
    assert "stereo_mode=top_bottom" in how and "--layout hsbs" in how


def test_anaglyph_does_not_overwrite_without_overwrite(clip, tmp_path, cache_dir):
    target = tmp_path / "frame.png"
    target.write_bytes(b"mine")
    assert_one_sentence(
        comfort("anaglyph", clip.path, "-o", target, cache=cache_dir), "--overwrite", before_decoding=True
    )
    assert target.read_bytes() == b"mine"
    result = comfort("anaglyph", clip.path, "-o", target, "--overwrite", cache=cache_dir)
    assert result.returncode == 0, result.stderr
    assert target.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("command", ["analyze", "reposition"])
def test_a_missing_input_leaves_no_output_folder(tmp_path, cache_dir, command):
    out = tmp_path / "o"
    assert_one_sentence(
        comfort(command, tmp_path / "nowhere.mp4", "-o", out, cache=cache_dir), "does not exist", before_decoding=True
    )
    assert not out.exists()


@pytest.mark.slow  # several whole runs
def test_a_second_analysis_removes_the_first_ones_stale_files(clip, tmp_path, cache_dir):
    two_shots = generate_clip(
        tmp_path / "two.mp4",
        [ShotSpec("venus", 24, 30.0), ShotSpec("tsukuba", 24, 10.0)],
        eye_width_px=320,
        eye_height_px=180,
    )
    out = tmp_path / "o"
    assert comfort("analyze", two_shots.path, "-o", out, *FAST, cache=cache_dir).returncode == 0
    assert (out / "report" / "shot_002.png").exists()
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout.strip()
    ours = [out / f".frames.{dead}-x1y2.part.csv", out / "report" / f".shot_002.{dead}-abc.part.png"]
    others = [out / ".frames.notes.part.csv", out / "frames.part.csv", out / "report" / "shot_002.txt"]
    for path in ours + others:
        path.write_text("left behind")
    assert comfort("analyze", clip.path, "-o", out, *FAST, cache=cache_dir).returncode == 0
    assert sorted(p.name for p in (out / "report").glob("shot_*.png")) == ["shot_001.png"]
    assert not any(p.exists() for p in ours), "temporaries of a dead run of ours are removed"
    assert all(p.exists() for p in others), "nothing else is touched"


@pytest.mark.slow  # several whole runs
def test_a_render_removes_the_videos_of_an_earlier_run_it_does_not_replace(subtitled_mkv, tmp_path, cache_dir):
    out = tmp_path / "o"
    render = ["-o", out, *FAST, "--preset", "ultrafast", "--no-subtitles"]
    assert comfort("reposition", subtitled_mkv, *render, "--container", "mp4", cache=cache_dir).returncode == 0
    assert {p.name for p in out.glob("film.*.mp4")} == {"film.sbs.mp4", "film.anaglyph.mp4"}
    assert comfort("reposition", subtitled_mkv, *render, "--anaglyph", "none", cache=cache_dir).returncode == 0
    assert sorted(p.name for p in out.glob("film.*.m*")) == ["film.sbs.mkv"]
