"""The subtitle depth formats pinned to their conventions: IMSC 1.1 tts:disparity read back by ttconv, the D-Cinema
file valid against ST 428-7:2014's schema, the 3D-plane file's bytes, and the readers' refusals."""

from __future__ import annotations

import math
import struct
import xml.etree.ElementTree as et
from pathlib import Path

import numpy as np
import pytest

from comfortkit.errors import UserError
from comfortkit.subtitling.cues import Box, Cue
from comfortkit.subtitling.dcdm import read_dcdm, write_dcdm
from comfortkit.subtitling.ofs import disparity_of_byte, offset_byte, ofs_bytes, read_ofs
from comfortkit.subtitling.placement import PlacedCue
from comfortkit.subtitling.read import read_subtitles
from comfortkit.subtitling.ttml import read_ttml, write_ttml

SCHEMA = Path(__file__).parent / "data" / "DCDMSubtitle-2014.xsd"
FPS = 24.0


def placed(number: int, start_s: float, end_s: float, depths_pct: list[float], text: str = "Hello") -> PlacedCue:
    frames = np.arange(round(start_s * FPS), round(end_s * FPS))
    depth = np.resize(np.repeat(depths_pct, math.ceil(len(frames) / len(depths_pct))), len(frames))
    cue = Cue(number, start_s, end_s, text, Box(0.3, 0.85, 0.4, 0.08), True, None, 1 / 15)
    return PlacedCue(cue, 1, 1, frames, FPS, cue.box, np.zeros(len(frames)), depth.astype(float), 0.3)


def test_ttml_disparity_is_negative_in_front_and_read_back_by_ttconv(tmp_path: Path) -> None:
    from ttconv import model
    from ttconv.imsc import reader
    from ttconv.style_properties import StyleProperties

    path = tmp_path / "subtitles.ttml"
    write_ttml(path, [placed(1, 1.0, 2.0, [1.25], "In front"), placed(2, 3.0, 4.0, [-0.5], "Behind")], FPS)
    document = reader.to_model(et.parse(path))
    paragraphs = [p for p in document.get_body().dfs_iterator() if isinstance(p, model.P)]
    values = [p.get_region().get_style(StyleProperties.Disparity) for p in paragraphs]
    # TTML2 §10.2.20: the region moves +v/2 in the right image and -v/2 in the left, so x_R - x_L = v: a cue in
    # front of the screen (comfortkit d = x_L - x_R > 0) has a negative tts:disparity, in % of the root width.
    assert [(v.value, v.units.value) for v in values] == [(-1.25, "%"), (0.5, "%")]
    assert [float(p.get_begin()) for p in paragraphs] == [1.0, 3.0]
    assert 'ttp:contentProfiles="http://www.w3.org/ns/ttml/profile/imsc1.1/text"' in path.read_text()
    again = read_ttml(path, 16 / 9)
    assert [c.disparity_pct for c in again.cues] == [1.25, -0.5] and again.carries_depth
    assert [c.text for c in again.cues] == ["In front", "Behind"]
    box = again.cues[0].box  # the region as written, its one line centred in it
    assert (box.x, box.y, box.w, box.h) == pytest.approx((0.3, 0.85, 0.4, 0.08))


def test_ttml_animates_a_moving_depth_with_set_steps(tmp_path: Path) -> None:
    path = tmp_path / "subtitles.ttml"
    write_ttml(path, [placed(1, 1.0, 2.0, [1.0, 0.5])], FPS)
    text = path.read_text()
    assert 'tts:disparity="-1%"' in text and "<set" in text and 'tts:disparity="-0.5%"' in text


def test_dcdm_is_valid_against_st_428_7_and_zposition_is_negative_nearer(tmp_path: Path) -> None:
    import xmlschema

    path = tmp_path / "subtitles_dcdm.xml"
    write_dcdm(path, [placed(1, 1.0, 2.0, [1.5], "Near\nsecond line"), placed(2, 3.0, 4.0, [1.0, 0.0])], FPS, "film")
    xmlschema.XMLSchema(SCHEMA).validate(path)
    text = path.read_text()
    assert 'Zposition="-1.50"' in text
    # a depth that moves: LoadVariableZ runs of z:edit units, named by VariableZ
    assert '<LoadVariableZ ID="z2">-1.00:12 0.00:12</LoadVariableZ>' in text and 'VariableZ="z2"' in text
    again = read_dcdm(path, 16 / 9)
    assert [c.disparity_pct for c in again.cues] == [1.5, 1.0]
    assert again.cues[0].text == "Near\nsecond line" and again.cues[0].start_s == 1.0


def test_ofs_bytes_follow_the_3d_plane_layout(tmp_path: Path) -> None:
    depths = np.array([1.0, -0.5, math.nan, 0.0, 20.0])
    data = ofs_bytes(depths, 24000 / 1001)
    assert data[:8] == b"\x89OFS\r\n\x1a\n" and data[8:12] == b"0100"
    assert data[28] == 0x10  # frame-rate code 1 (23.976) in the high nibble, no drop frame
    assert data[29] == 1 and data[30:33] == b"\0\0\0"  # one roll, reserved, marker bits
    assert struct.unpack(">II", data[33:41]) == (0, 5)  # start timecode, frame count (big-endian)
    # per eye px of a 1920 px view, rounded towards the viewer; bit 7 = behind; 0x80 = no depth; 127 at most
    assert list(data[41:]) == [10, 0x84, 0x80, 0, 127]
    assert len(data) == 41 + 5
    assert offset_byte(-0.5) == 0x84 and disparity_of_byte(0x8C) == pytest.approx(-2 * 12 / 1920 * 100)
    path = tmp_path / "plane.ofs"
    path.write_bytes(data)
    fps, back = read_ofs(path)
    assert fps == pytest.approx(23.976, abs=1e-3)
    assert back[:2] == pytest.approx([10 * 2 / 19.2, -4 * 2 / 19.2]) and math.isnan(back[2])
    little = data[:37] + struct.pack("<I", 5) + bytes(8) + data[41:]  # OFSExtractor's later writers
    path.write_bytes(little)
    assert len(read_ofs(path)[1]) == 5


def test_interop_dcsubtitle_and_webvtt_line_settings_are_read(tmp_path: Path) -> None:
    interop = tmp_path / "interop.xml"
    interop.write_text(
        '<DCSubtitle Version="1.0"><Font Size="42"><Subtitle SpotNumber="1" TimeIn="00:00:01:125" '
        'TimeOut="00:00:02:000"><Text VAlign="bottom" VPosition="10" ZPosition="-1.5">Near</Text></Subtitle>'
        "</Font></DCSubtitle>"
    )
    (cue,) = read_subtitles(interop, 16 / 9).cues
    assert cue.start_s == 1.5 and cue.disparity_pct == 1.5  # 250 ticks a second; ZPosition negative = nearer
    assert cue.font_size == pytest.approx(42 / (11 * 72)) and cue.box.y + cue.box.h > 0.85
    vtt = tmp_path / "a.vtt"
    vtt.write_text("WEBVTT\n\n00:01.000 --> 00:02.000 line:10%\ntop\n\n00:03.000 --> 00:04.000 line:-1\nlast\n")
    top, last = read_subtitles(vtt, 16 / 9).cues
    assert top.box.y == pytest.approx(0.10) and last.box.y + last.box.h == pytest.approx(1.0)


def test_ass_alignment_and_srt_top_tag_place_the_box(tmp_path: Path) -> None:
    srt = tmp_path / "a.srt"
    srt.write_text("1\n00:00:01,000 --> 00:00:02,000\n{\\an8}Top line\n\n2\n00:00:03,000 --> 00:00:04,000\nBottom\n")
    cues = read_subtitles(srt, 16 / 9).cues
    assert cues[0].box.y < 0.2 < 0.7 < cues[1].box.y and cues[0].text == "Top line"
    assert cues[1].box.y + cues[1].box.h == pytest.approx(0.95)  # EBU R 95 graphics-safe bottom
    ass = tmp_path / "a.ass"
    ass.write_text(
        "[Script Info]\nPlayResX: 1920\nPlayResY: 1080\n\n[V4+ Styles]\nFormat: Name, Fontname, Fontsize, "
        "PrimaryColour, SecondaryColour, OutlineColour, BackColour, Bold, Italic, Underline, StrikeOut, ScaleX, "
        "ScaleY, Spacing, Angle, BorderStyle, Outline, Shadow, Alignment, MarginL, MarginR, MarginV, Encoding\n"
        "Style: Default,Arial,54,&H00FFFFFF,&H000000FF,&H00000000,&H00000000,0,0,0,0,100,100,0,0,1,2,0,2,10,10,108,1"
        "\n\n[Events]\nFormat: Layer, Start, End, Style, Name, MarginL, MarginR, MarginV, Effect, Text\n"
        "Dialogue: 0,0:00:01.00,0:00:02.00,Default,,0,0,0,,Hello\n"
    )
    cue = read_subtitles(ass, 16 / 9).cues[0]
    assert cue.font_size == pytest.approx(54 / 1080)
    assert cue.box.y + cue.box.h == pytest.approx(1 - 108 / 1080)  # MarginV in PlayResY


@pytest.mark.parametrize(
    ("name", "text", "words"),
    [
        ("broken.srt", "1\n00:00:01,000 --> 00:00:02,000\nok\n\n2\n00:00:03,000 --> 00:0x:04,000\nbad\n", ["line 6"]),
        ("missing.srt", "1\n00:00:01,000 --> 00:00:02,000\nok\n\n2\nno timing\n", ["line 6", "cue 2"]),
        ("notxml.ttml", "<tt><body><p>unclosed</body>", ["line 1", "XML"]),
        ("empty.vtt", "WEBVTT\n\n", ["no cue"]),
        (
            "bad.ass",
            "[Events]\nFormat: Layer, Start, End, Style, Name, MarginL, MarginR, MarginV, Effect, Text\n"
            "Dialogue: 0,0:00:0x.00,0:00:02.00,Default,,0,0,0,,Hi\n",
            ["line 3", "Dialogue"],
        ),
        (
            "bad.xml",
            '<SubtitleReel xmlns="http://www.smpte-ra.org/schemas/428-7/2014/DCST"><SubtitleList>'
            '<Subtitle TimeIn="00:00:01:00" TimeOut="soon"><Text>x</Text></Subtitle></SubtitleList></SubtitleReel>',
            ["'soon'", "HH:MM:SS:EE"],
        ),
    ],
)
def test_a_bad_subtitle_file_is_one_sentence_naming_the_line(tmp_path: Path, name: str, text: str, words) -> None:
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(UserError) as raised:
        read_subtitles(path, 16 / 9)
    assert all(word in str(raised.value) for word in words), raised.value
    assert str(raised.value).count(". ") == 0


def test_only_the_band_of_rows_under_the_boxes_is_matched() -> None:
    from comfortkit.subtitling.measure import band

    assert band([(100, 300, 200, 30)], 360) == (300 - 22, 352)  # 6 % of the height of context each side
    assert band([(100, 10, 200, 30), (100, 300, 200, 30)], 360) == (0, 360)  # top and bottom: the whole frame
    assert band([(0, 0, 10, 5)], 100) == (0, 21)  # at least 16 rows of context


def test_ttml_a_style_ttconv_cannot_read_is_dropped_but_a_bad_time_refused(tmp_path: Path) -> None:
    good = tmp_path / "good.ttml"
    good.write_text(
        '<tt xmlns="http://www.w3.org/ns/ttml" xmlns:tts="http://www.w3.org/ns/ttml#styling" xml:lang="en"><head>'
        '<layout><region xml:id="r" tts:origin="10% 80%" tts:extent="80% 10%" tts:displayAlign="after"/></layout>'
        '</head><body><div><p region="r" begin="1s" end="2s" tts:fontSize="huge">styled</p></div></body></tt>'
    )
    (cue,) = read_subtitles(good, 16 / 9).cues
    assert (cue.box.x, cue.box.w) == pytest.approx((0.1, 0.8)) and cue.box.y + cue.box.h == pytest.approx(0.9)
    bad = tmp_path / "bad.ttml"
    bad.write_text(good.read_text().replace('begin="1s"', 'begin="soon"'))
    with pytest.raises(UserError, match="begin"):
        read_subtitles(bad, 16 / 9)
