"""`comfort reposition` end to end on a generated clip with exact ground truth and an audio track.

Re-analysing the re-rendered video shows every feasible shot inside the recipe's budget; the
outputs keep the input's frame count, timestamps and audio.
"""

import csv
from pathlib import Path

import av
import cv2
import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.cli.anaglyph import anaglyph as anaglyph_command
from comfortkit.cli.reposition import reposition
from comfortkit.display import DISPLAY_PRESETS
from comfortkit.errors import UserError
from comfortkit.groundtruth.synth import ShotSpec, generate_clip
from comfortkit.io.open import open_stereo
from comfortkit.io.output_settings import EncodeSettings
from comfortkit.io.video import DecodeLog
from comfortkit.render.anaglyph import anaglyph
from comfortkit.render.rerender import FramePlan, rerender
from comfortkit.report.zdp_files import ZDP_COLUMNS
from comfortkit.repositioning.recipe import load_recipe

EYE_W, EYE_H, FPS = 480, 270, 24.0
AUDIO_RATE = 48000
SHOTS = [
    ShotSpec("tsukuba", 24, 10.0),  # 1.6 %W in front: outside, fixable
    ShotSpec("venus", 24, 12.0, 15.0),  # drifting behind, fixable
    ShotSpec("teddy", 24, 20.0),
]  # range 6 %W: wider than Sky's 3 %W, infeasible
TOLERANCE_PCT = 0.2


def add_audio(video: Path, target: Path, seconds: float) -> Path:
    """``video`` remuxed with a stereo AAC sine track of ``seconds``."""
    with av.open(str(video)) as source, av.open(str(target), "w") as out:
        stream = out.add_stream_from_template(source.streams.video[0])
        audio = out.add_stream("aac", rate=AUDIO_RATE)
        audio.layout = "stereo"
        for packet in source.demux(source.streams.video[0]):
            if packet.dts is not None:
                packet.stream = stream
                out.mux(packet)
        samples = int(seconds * AUDIO_RATE)
        tone = (0.2 * np.sin(2 * np.pi * 440.0 * np.arange(samples) / AUDIO_RATE)).astype(np.float32)
        for start in range(0, samples, 1024):
            chunk = tone[start : start + 1024]
            frame = av.AudioFrame.from_ndarray(np.stack([chunk, chunk]), format="fltp", layout="stereo")
            frame.sample_rate, frame.pts = AUDIO_RATE, start
            for packet in audio.encode(frame):
                out.mux(packet)
        for packet in audio.encode():
            out.mux(packet)
    return target


def stream_facts(path: Path) -> dict:
    """Video frame count and timestamps, audio duration (s) and audio payload of a file."""
    with av.open(str(path)) as container:
        pts = [frame.pts for frame in container.decode(video=0)]
    with av.open(str(path)) as container:
        packets = (
            [p for p in container.demux(container.streams.audio[0]) if p.dts is not None]
            if container.streams.audio
            else []
        )
        audio_s = sum(p.duration for p in packets) * float(packets[0].time_base) if packets else 0.0
        payload = b"".join(bytes(p) for p in packets)
    return {"frames": len(pts), "pts": pts, "audio_s": audio_s, "audio": payload}


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    folder = tmp_path_factory.mktemp("clip")
    generated = generate_clip(
        folder / "video.mp4", SHOTS, eye_width_px=EYE_W, eye_height_px=EYE_H, layout="hsbs", fps=FPS
    )
    return generated, add_audio(generated.path, folder / "film.mp4", 3.0)


def cli() -> typer.Typer:
    app = typer.Typer()
    app.command("reposition")(reposition)
    app.command("anaglyph")(anaglyph_command)
    return app


ANALYSIS = ["--width", str(EYE_W), "--analysis-fps", "6", "--preset", "veryfast"]


@pytest.fixture(scope="module")
def repositioned(clip, tmp_path_factory):
    _, film = clip
    out = tmp_path_factory.mktemp("out")
    cache = tmp_path_factory.mktemp("cache")
    result = CliRunner().invoke(
        cli(), ["reposition", str(film), "--recipe", "tv-sky", "--out", str(out), "--cache-dir", str(cache), *ANALYSIS]
    )
    assert result.exit_code == 0, result.output + repr(result.exception)
    return out, cache


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_trajectory_outputs_follow_the_contract(clip, repositioned):
    generated, _ = clip
    out, _ = repositioned
    rows = read_csv(out / "zdp.csv")
    assert list(rows[0]) == ZDP_COLUMNS
    assert len(rows) == len(generated.truth)
    for row in rows:
        assert float(row["zdp_shift_pct"]) == pytest.approx(float(row["zdp_shift_px"]) * 100.0 / EYE_W, abs=1e-3)
        if row["disp_p1_pct_before"]:  # analysed frames, black edges: after = before - shift
            assert float(row["disp_p99_pct_after"]) == pytest.approx(
                float(row["disp_p99_pct_before"]) - float(row["zdp_shift_pct"]), abs=1e-3
            )
    shots = read_csv(out / "report" / "zdp_shots.csv")
    assert [s["status_after"] for s in shots] == ["inside", "inside", "infeasible"]
    assert all(float(s["max_speed_pct_per_s"]) <= 1.0 + 1e-3 for s in shots)  # tv-sky: 1 %W/s
    assert (out / "report" / "zdp_depth_script.png").stat().st_size > 10_000


def test_outputs_keep_frames_timestamps_and_audio(clip, repositioned):
    _, film = clip
    out, _ = repositioned
    source = stream_facts(film)
    assert source["audio_s"] > 2.9
    for name in ("film.sbs.mp4", "film.anaglyph.mp4"):
        facts = stream_facts(out / name)
        assert facts["frames"] == source["frames"] == len(SHOTS) * 24
        assert facts["pts"] == source["pts"]
        assert facts["audio_s"] == pytest.approx(source["audio_s"], abs=1e-9)
        assert facts["audio"] == source["audio"]  # remuxed, not re-encoded
    with av.open(str(out / "film.sbs.mp4")) as container:
        assert (container.streams.video[0].width, container.streams.video[0].height) == (
            EYE_W,
            EYE_H,
        )  # half-SBS as input
    with av.open(str(out / "film.anaglyph.mp4")) as container:
        assert (container.streams.video[0].width, container.streams.video[0].height) == (EYE_W, EYE_H)


def test_reanalysis_shows_every_feasible_shot_inside_the_budget(clip, repositioned):
    generated, _ = clip
    out, cache = repositioned
    recipe = load_recipe("tv-sky")
    limits = recipe.limits
    planned = read_csv(out / "zdp.csv")
    shift_pct = np.array([float(r["zdp_shift_pct"]) for r in planned])
    feasible_shots = {
        int(s["shot"]) for s in read_csv(out / "report" / "zdp_shots.csv") if s["status_before"] != "infeasible"
    }
    assert feasible_shots == {1, 2}
    settings = AnalysisSettings(
        display=DISPLAY_PRESETS["tv-65"], budget="sky", matching_width_px=EYE_W, analysis_fps=6.0, cache_root=cache
    )
    after = analyze(out / "film.sbs.mp4", settings)
    table = after.frames
    truth = {t.frame: t for t in generated.truth}
    checked = 0
    for i, frame in enumerate(table.frame):
        t = truth[int(frame)]
        if t.shot not in feasible_shots:
            continue
        checked += 1
        p1, p99 = table.disp_p1_pct[i], table.disp_p99_pct[i]
        assert p99 <= limits.front_max_pct + TOLERANCE_PCT and p1 >= -limits.behind_max_pct - TOLERANCE_PCT
        # and it is where the plan put it: the exact ground truth moved by the planned shift
        assert p99 == pytest.approx(t.disp_p99_pct - shift_pct[frame], abs=TOLERANCE_PCT)
        assert p1 == pytest.approx(float(planned[frame]["disp_p1_pct_after"]), abs=TOLERANCE_PCT)
    assert checked >= 8
    before = analyze(clip[1], settings)
    assert (before.frames.disp_p99_pct[before.frames.shot == 1] > limits.front_max_pct + 0.3).all()  # it was outside


def test_dry_run_writes_only_the_trajectory_and_report(clip, repositioned, tmp_path):
    _, film = clip
    _, cache = repositioned
    result = CliRunner().invoke(
        cli(),
        [
            "reposition",
            str(film),
            "--recipe",
            "behind-screen",
            "--out",
            str(tmp_path),
            "--cache-dir",
            str(cache),
            "--dry-run",
            *ANALYSIS,
        ],
    )
    assert result.exit_code == 0, result.output + repr(result.exception)
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file())
    assert [w for w in written if not w.startswith("report/thumbs/")] == [
        "report/index.html",
        "report/markers.edl",
        "report/shots.otio",
        "report/zdp_depth_script.png",
        "report/zdp_nuke.csv",
        "report/zdp_shots.csv",
        "zdp.csv",
    ]
    rows = read_csv(tmp_path / "zdp.csv")
    feasible_after = [float(r["disp_p99_pct_after"]) for r in rows if r["feasible"] == "1"]
    assert max(feasible_after) <= 1e-6  # behind-screen: nothing in front


def test_rerender_with_crop_and_window_keeps_the_frame_count(clip, tmp_path):
    _, film = clip
    source = open_stereo(film)
    count = len(SHOTS) * 24
    plan = FramePlan(np.full(count, 6.0), np.full(count, 6.0), np.full(count, 4.0), np.zeros(count))
    result = rerender(
        source, plan, tmp_path / "x.sbs.mp4", source.layout, None, "dubois", EncodeSettings(preset="ultrafast")
    )
    assert result.frames == count and stream_facts(tmp_path / "x.sbs.mp4")["frames"] == count
    with pytest.raises(UserError, match="input"):
        rerender(source, plan, film, source.layout, None, "dubois", EncodeSettings(preset="ultrafast"))


def test_anaglyph_command_writes_the_frame(clip, tmp_path):
    _, film = clip
    target = tmp_path / "frame.png"
    result = CliRunner().invoke(
        cli(), ["anaglyph", str(film), "--frame", "30", "-o", str(target), "--method", "dubois"]
    )
    assert result.exit_code == 0, result.output + repr(result.exception)
    written = cv2.cvtColor(cv2.imread(str(target)), cv2.COLOR_BGR2RGB)
    source = open_stereo(film)
    decoded = next(d for d in source.frames(DecodeLog()) if d.index == 30)
    assert np.array_equal(written, anaglyph(*source.views_rgb(decoded), "dubois"))
    missing = CliRunner().invoke(cli(), ["anaglyph", str(film), "--frame", "999", "-o", str(target)])
    assert isinstance(missing.exception, UserError)


def test_bad_input_is_a_user_error(tmp_path):
    result = CliRunner().invoke(cli(), ["reposition", str(tmp_path / "none.mp4"), "--out", str(tmp_path / "o")])
    assert isinstance(result.exception, UserError)
    result = CliRunner().invoke(cli(), ["reposition", str(tmp_path / "none.mp4"), "--recipe", "nope"])
    assert isinstance(result.exception, UserError) and "nope" in str(result.exception)


def test_subtitles_are_carried_unchanged(clip, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    import subprocess

    generated, _ = clip
    subtitles = tmp_path / "film.srt"
    subtitles.write_text("1\n00:00:00,200 --> 00:00:01,000\nHello\n\n2\n00:00:01,500 --> 00:00:02,500\nWorld\n")
    film = tmp_path / "subtitled.mp4"
    subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-v",
            "error",
            "-i",
            str(generated.path),
            "-i",
            str(subtitles),
            "-map",
            "0",
            "-map",
            "1",
            "-c:v",
            "copy",
            "-c:s",
            "mov_text",
            str(film),
        ],
        check=True,
    )

    def cues(path):
        with av.open(str(path)) as container:
            return [(p.pts, bytes(p)) for p in container.demux(container.streams.subtitles[0]) if p.dts is not None]

    source = open_stereo(film)
    rerender(
        source,
        FramePlan.unshifted(len(SHOTS) * 24),
        tmp_path / "out.mp4",
        source.layout,
        None,
        "dubois",
        EncodeSettings(preset="ultrafast"),
    )
    assert any(b"World" in payload for _, payload in cues(film))
    assert cues(tmp_path / "out.mp4") == cues(film)


def test_crop_and_rescale_output_is_inside_the_budget_too(clip, repositioned, tmp_path):
    _, film = clip
    _, cache = repositioned
    recipe = tmp_path / "crop.toml"
    recipe.write_text('[budget]\nrule = "sky"\n[render]\nedge = "crop"\nanaglyph = "gray"\n')
    out = tmp_path / "out"
    result = CliRunner().invoke(
        cli(),
        [
            "reposition",
            str(film),
            "--recipe",
            str(recipe),
            "--out",
            str(out),
            "--cache-dir",
            str(cache),
            "--anaglyph",
            "none",
            *ANALYSIS,
        ],
    )
    assert result.exit_code == 0, result.output + repr(result.exception)
    assert not (out / "film.anaglyph.mp4").exists()
    planned = read_csv(out / "zdp.csv")
    settings = AnalysisSettings(
        display=DISPLAY_PRESETS["tv-65"], budget="sky", matching_width_px=EYE_W, analysis_fps=6.0, cache_root=cache
    )
    after = analyze(out / "film.sbs.mp4", settings)
    for i, frame in enumerate(after.frames.frame):
        row = planned[int(frame)]
        if int(row["shot"]) == 1:  # static and feasible: cropped by its |Δ|, disparities scaled by N/(N-|Δ|)
            assert after.frames.disp_p99_pct[i] <= 1.0 + TOLERANCE_PCT
            assert after.frames.disp_p99_pct[i] == pytest.approx(float(row["disp_p99_pct_after"]), abs=TOLERANCE_PCT)
    shot_one = [r for r in planned if r["shot"] == "1" and r["disp_p99_pct_before"]]
    before, shift = float(shot_one[0]["disp_p99_pct_before"]), float(shot_one[0]["zdp_shift_pct"])
    crop = float(read_csv(out / "report" / "zdp_shots.csv")[0]["crop_px"])
    assert crop == pytest.approx(abs(shift) * EYE_W / 100.0, abs=1e-3)
    assert float(shot_one[0]["disp_p99_pct_after"]) == pytest.approx(
        (before - shift) * EYE_W / (EYE_W - crop), abs=1e-3
    )
