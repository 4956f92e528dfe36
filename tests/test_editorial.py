"""The edit suite's language: cuts from EDL / FCP XML / FCP X XML / OTIO files, shots and markers back, timecode
columns.
"""

from __future__ import annotations

import csv

import opentimelineio as otio
import pytest
from conftest import comfort
from test_cli_analyze import rows

from comfortkit.analysis.shots import read_cut_list
from comfortkit.errors import UserError
from comfortkit.groundtruth.synth import ShotSpec, generate_clip
from comfortkit.io.timecode import Clock
from comfortkit.io.video import probe

RATE = 25
LENGTHS = [30, 15, 35, 20]
"""Shot lengths (frames) of the edit: cuts at 30, 45 and 80."""
SOURCE_STARTS = ["10:00:00:00", "12:34:56:10", "10:00:05:00", "08:00:00:00"]
"""Source timecodes of the events, unrelated to the record side: a reader that took them would find other cuts."""
CUTS = [30, 45, 80]


def edl_text(record_start: str, rate: float = RATE, drop: bool = False) -> str:
    """A CMX 3600 EDL of LENGTHS, as an editor writes it: record timecode from ``record_start``."""
    clock = Clock.of_file(rate, record_start)
    source = [Clock.of_file(rate, tc.replace(":", ";") if drop else tc) for tc in SOURCE_STARTS]
    lines = ["TITLE: known cuts", f"FCM: {'DROP FRAME' if drop else 'NON-DROP FRAME'}", ""]
    at = 0
    for event, (length, src) in enumerate(zip(LENGTHS, source), start=1):
        lines.append(
            f"{event:03d}  R{event:03d}    V     C        {src.timecode(0)} {src.timecode(length)} "
            f"{clock.timecode(at)} {clock.timecode(at + length)}"
        )
        lines.append(f"* FROM CLIP NAME: reel{event}.mov")
        at += length
    return "\n".join(lines) + "\n"


def known_timeline(record_start: str | None) -> otio.schema.Timeline:
    """The same edit as an OTIO timeline (record start as the timeline's global start time)."""
    timeline = otio.schema.Timeline(
        name="known cuts", global_start_time=otio.opentime.from_timecode(record_start, RATE) if record_start else None
    )
    track = otio.schema.Track(kind=otio.schema.TrackKind.Video)
    timeline.tracks.append(track)
    for i, (length, source) in enumerate(zip(LENGTHS, SOURCE_STARTS)):
        start = otio.opentime.from_timecode(source, RATE)
        track.append(
            otio.schema.Clip(
                name=f"reel{i}",
                source_range=otio.opentime.TimeRange(start, otio.opentime.RationalTime(length, RATE)),
                media_reference=otio.schema.ExternalReference(
                    target_url=f"file:///media/reel{i}.mov",
                    available_range=otio.opentime.TimeRange(start, otio.opentime.RationalTime(1000, RATE)),
                ),
            )
        )
    return timeline


def test_an_edl_gives_its_record_side_cuts_from_the_files_start_timecode(tmp_path):
    edl = tmp_path / "edit.edl"
    edl.write_text(edl_text("01:00:00:00"))
    assert read_cut_list(edl, Clock.of_file(RATE, "01:00:00:00")) == CUTS
    assert read_cut_list(edl, Clock.of_file(RATE, None)) == CUTS  # no file timecode: the edit starts at frame 0
    # The file starts 2 s before the edit: the edit's first event is a cut too, every cut 50 frames later.
    assert read_cut_list(edl, Clock.of_file(RATE, "00:59:58:00")) == [50] + [c + 50 for c in CUTS]
    with pytest.raises(UserError, match="before the file's start timecode"):
        read_cut_list(edl, Clock.of_file(RATE, "02:00:00:00"))


def test_a_drop_frame_edl_at_29_97(tmp_path):
    edl = tmp_path / "df.edl"
    edl.write_text(edl_text("00:00:59;00", rate=30000 / 1001, drop=True))
    assert "00:01:00;02" in edl.read_text()  # the first cut, 30 frames on, skips the dropped ;00 and ;01
    assert read_cut_list(edl, Clock.of_file(30000 / 1001, "00:00:59;00")) == CUTS
    assert read_cut_list(edl, Clock.of_file(30000 / 1001, "00:01:00;02")) == [c - 30 for c in CUTS if c > 30]


@pytest.mark.parametrize("adapter,suffix", [("otio_json", ".otio"), ("fcp_xml", ".xml"), ("fcpx_xml", ".fcpxml")])
def test_otio_and_xml_edits_give_the_same_cuts(tmp_path, adapter, suffix):
    path = tmp_path / f"edit{suffix}"
    otio.adapters.write_to_file(known_timeline("01:00:00:00"), str(path), adapter_name=adapter)
    assert read_cut_list(path, Clock.of_file(RATE, None)) == CUTS
    if adapter != "fcpx_xml":  # the FCP X adapter drops the sequence start; the others keep 01:00:00:00
        assert read_cut_list(path, Clock.of_file(RATE, "00:59:58:00")) == [50] + [c + 50 for c in CUTS]


def test_a_broken_edit_is_one_sentence(tmp_path):
    bad = tmp_path / "bad.edl"
    bad.write_text("TITLE: x\n001  R1 V C 10:00:00:00 10:00:01:00 01:00:00:00 01:00:03:00\n")  # durations disagree
    with pytest.raises(UserError, match="Cannot read the edit"):
        read_cut_list(bad, Clock.of_file(RATE, None))


def test_clock_timecodes():
    assert Clock.of_file(25, None).timecode(90_000) == "01:00:00:00"
    assert Clock.of_file(30000 / 1001, None).timecode(1800) == "00:01:00;02"  # drop-frame skips ;00 and ;01
    assert Clock.of_file(60000 / 1001, "01:00:00;00").timecode(0) == "01:00:00;00"
    assert Clock.of_file(24, "10:00:00:00").timecode(24) == "10:00:01:00"
    assert Clock.of_file(15, None).timecode(16) == "00:00:01:01"  # not an SMPTE rate: non-drop at 15


@pytest.mark.parametrize("suffix", [".mp4", ".mkv"])
def test_the_files_start_timecode_is_read(tmp_path, suffix):
    clip = generate_clip(
        tmp_path / f"tc{suffix}",
        [ShotSpec("venus", 3, 0.0)],
        eye_width_px=128,
        eye_height_px=96,
        timecode="01:02:03:04",
    )
    assert probe(clip.path).timecode == "01:02:03:04"
    assert (
        probe(
            generate_clip(
                tmp_path / f"none{suffix}", [ShotSpec("venus", 2, 0.0)], eye_width_px=128, eye_height_px=96
            ).path
        ).timecode
        is None
    )


@pytest.fixture(scope="module")
def edited(tmp_path_factory):
    """A clip with a start timecode, cut as the EDL says, analysed with that EDL as --cuts."""
    folder = tmp_path_factory.mktemp("edit")
    specs = [
        ShotSpec(p, n, s) for p, n, s in zip(("tsukuba", "venus", "teddy", "tsukuba"), LENGTHS, (9.0, 8.0, 10.0, 9.5))
    ]
    clip = generate_clip(
        folder / "edit.mp4", specs, eye_width_px=320, eye_height_px=180, fps=RATE, timecode="01:00:00:00"
    )
    assert clip.cut_frames == CUTS
    edl = folder / "edit.edl"
    edl.write_text(edl_text("01:00:00:00"))
    out = folder / "out"
    result = comfort(
        "analyze",
        str(clip.path),
        "-o",
        str(out),
        "--cuts",
        str(edl),
        "--analysis-fps",
        "5",
        "--width",
        "320",
        cache=folder / "cache",
    )
    assert result.returncode == 0, result.stderr
    return clip, edl, out


def test_analyze_takes_the_edl_and_writes_timecodes(edited):
    _, _, out = edited
    shots = rows(out / "shots.csv")
    assert [(int(s["start_frame"]), int(s["end_frame"])) for s in shots] == [(0, 29), (30, 44), (45, 79), (80, 99)]
    assert [(s["start_timecode"], s["end_timecode"]) for s in shots] == [
        ("01:00:00:00", "01:00:01:04"),
        ("01:00:01:05", "01:00:01:19"),
        ("01:00:01:20", "01:00:03:04"),
        ("01:00:03:05", "01:00:03:24"),
    ]
    clock = Clock.of_file(RATE, "01:00:00:00")
    assert all(r["timecode"] == clock.timecode(int(r["frame"])) for r in rows(out / "frames.csv"))


def test_shots_otio_reads_back_with_shots_and_markers(edited):
    clip, _, out = edited
    shots = rows(out / "shots.csv")
    timeline = otio.adapters.read_from_file(str(out / "report" / "shots.otio"))
    assert timeline.global_start_time == otio.opentime.from_timecode("01:00:00:00", RATE)
    clips = list(timeline.find_clips())
    assert [c.name for c in clips] == [f"shot {int(s['shot']):03d}" for s in shots]
    assert [(c.source_range.start_time.to_frames(), c.source_range.duration.to_frames()) for c in clips] == [
        (90_000 + int(s["start_frame"]), int(s["end_frame"]) - int(s["start_frame"]) + 1) for s in shots
    ]
    assert clips[0].media_reference.target_url == clip.path.resolve().as_uri()
    colours = {"warn": otio.schema.MarkerColor.YELLOW, "fail": otio.schema.MarkerColor.RED}
    flagged = [s for s in shots if s["verdict"] != "ok"]
    assert flagged
    for c, s in zip(clips, shots):
        if s["verdict"] == "ok":
            assert not c.markers
            continue
        (marker,) = c.markers
        assert marker.color == colours[s["verdict"]]
        assert marker.name == s["reasons"].split("; ")[0]
        assert marker.marked_range == c.source_range
    # A shot list written back as an edit gives the same cuts again (the record side starts at the file's timecode).
    assert read_cut_list(out / "report" / "shots.otio", Clock.of_file(RATE, "01:00:00:00")) == CUTS


def test_markers_edl_has_one_marker_per_flagged_shot(edited):
    _, _, out = edited
    shots = rows(out / "shots.csv")
    lines = (out / "report" / "markers.edl").read_text().splitlines()
    events = [line.split() for line in lines if line[:3].isdigit()]
    notes = [line for line in lines if line.startswith(" |C:")]
    flagged = [s for s in shots if s["verdict"] != "ok"]
    assert [e[4] for e in events] == [s["start_timecode"] for s in flagged]
    for note, s in zip(notes, flagged):
        length = int(s["end_frame"]) - int(s["start_frame"]) + 1
        colour = "Red" if s["verdict"] == "fail" else "Yellow"
        assert (
            note == f" |C:ResolveColor{colour} |M:shot {int(s['shot']):03d} {s['reasons'].split('; ')[0]} |D:{length}"
        )


@pytest.mark.slow  # a whole reposition
def test_reposition_writes_the_zdp_for_a_compositor(edited, tmp_path):
    clip, edl, _ = edited
    out = tmp_path / "repo"
    result = comfort(
        "reposition",
        str(clip.path),
        "--dry-run",
        "-o",
        str(out),
        "--cuts",
        str(edl),
        "--analysis-fps",
        "5",
        "--width",
        "320",
        cache=tmp_path / "cache",
    )
    assert result.returncode == 0, result.stderr
    zdp = rows(out / "zdp.csv")
    with open(out / "report" / "zdp_nuke.csv", newline="") as f:
        nuke = list(csv.DictReader(f))
    assert len(nuke) == len(zdp) == 100
    for z, n in zip(zdp, nuke):
        assert n["frame"] == z["frame"] and n["shot"] == z["shot"] and n["zdp_shift_px"] == z["zdp_shift_px"]
        assert float(n["left_shift_px"]) == pytest.approx(-float(z["zdp_shift_px"]) / 2, abs=1e-4)
        assert float(n["right_shift_px"]) == pytest.approx(float(z["zdp_shift_px"]) / 2, abs=1e-4)
    assert (
        nuke[30]["start_timecode"] == "01:00:01:05"
        and nuke[30]["end_timecode"] == "01:00:01:19"
        and nuke[30]["timecode"] == "01:00:01:05"
    )
