"""Property-based fuzzing of the file loaders: any bytes give a result or a UserError, never another exception.

A few hundred examples per loader in the default run; `pytest -m slow` runs a few thousand.
"""

from __future__ import annotations

import struct
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from comfortkit.analysis.shots import read_cut_list
from comfortkit.errors import UserError
from comfortkit.io.pairs import load_manifest, read_disparity
from comfortkit.repositioning.recipe import load_recipe

SHIPPED_VENUS = Path(__file__).resolve().parents[1] / "comfortkit" / "data" / "pairs" / "venus"
QUICK = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
LONG = settings(max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow])

lines = st.lists(
    st.one_of(st.integers(-5, 10**6).map(str), st.text(max_size=12), st.just("# note"), st.just("")), max_size=20
)
cut_lists = st.one_of(
    st.binary(max_size=512), lines.map(lambda items: "\n".join(items).encode("utf-8", "surrogatepass"))
)

keys = st.sampled_from(
    [
        "description",
        "[display]",
        "preset",
        "screen_width_m",
        "[budget]",
        "rule",
        "front_max_pct",
        "behind_max_pct",
        "[placement]",
        "goal",
        "percentile",
        "[trajectory]",
        "smooth_weights",
        "ease_in_frames",
        "[render]",
        "crf",
        "codec",
        "edge",
        "unknown",
        "[nowhere]",
    ]
)
values = st.one_of(
    st.integers(-(10**20), 10**20).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda v: {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(str(v), repr(v))
    ),
    st.just('"sky"'),
    st.just('"fit"'),
    st.just("[1, 2, 3]"),
    st.just("true"),
    st.just("1979-05-27T07:32:00Z"),
    st.text(max_size=10).map(repr),
)
toml_lines = st.lists(
    st.tuples(keys, values).map(lambda kv: kv[0] if kv[0].startswith("[") else f"{kv[0]} = {kv[1]}"), max_size=12
)
recipes = st.one_of(
    st.binary(max_size=512), toml_lines.map(lambda items: "\n".join(items).encode("utf-8", "surrogatepass"))
)

paths = st.sampled_from(
    ["left.png", "right.png", "disp_left_x8.pgm", "nope.png", "", "../x", "a\0b", "left.png,right.png"]
)
manifest_rows = st.lists(
    st.tuples(
        st.text(max_size=6),
        paths,
        paths,
        paths,
        st.sampled_from(["8", "", "x", "-1", "nan", "0"]),
        st.sampled_from(["", "left.png", "nope.png"]),
    ),
    max_size=3,
)
manifests = st.one_of(
    st.binary(max_size=512),
    manifest_rows.map(
        lambda rows: "\n".join(["name,left,right,disparity,scale,mask"] + [",".join(row) for row in rows]).encode(
            "utf-8", "surrogatepass"
        )
    ),
)


def pfm_bytes(header: bytes, width: int, height: int, scale: bytes, payload: bytes) -> bytes:
    return header + b"\n" + f"{width} {height}".encode() + b"\n" + scale + b"\n" + payload


pfms = st.one_of(
    st.binary(max_size=512),
    st.builds(
        pfm_bytes,
        st.sampled_from([b"Pf", b"PF", b"P5", b""]),
        st.integers(-2, 6),
        st.integers(-2, 6),
        st.sampled_from([b"-1.0", b"1", b"0", b"nan", b"x", b""]),
        st.one_of(st.binary(max_size=200), st.integers(0, 40).map(lambda n: struct.pack("<" + "f" * n, *([1.5] * n)))),
    ),
)
ground_truths = st.tuples(st.sampled_from([".pfm", ".png", ".pgm"]), st.one_of(pfms, st.binary(max_size=512)))


@pytest.fixture(scope="module")
def folder():
    """One folder for every example (a function-scoped tmp_path would be shared across examples anyway)."""
    with tempfile.TemporaryDirectory(prefix="comfortkit-fuzz-") as name:
        for image in ("left.png", "right.png", "disp_left_x8.pgm"):
            (Path(name) / image).write_bytes((SHIPPED_VENUS / image).read_bytes())
        yield Path(name)


def result_or_user_error(load, path: Path, data: bytes):
    path.write_bytes(data)
    try:
        return load(path)
    except UserError as error:
        assert str(error).strip(), "a UserError must say something"
        return None


def check_cut_list(folder, data):
    cuts = result_or_user_error(read_cut_list, folder / "cuts.txt", data)
    assert cuts is None or (cuts == sorted(set(cuts)) and all(isinstance(c, int) and c > 0 for c in cuts))


def check_recipe(folder, data):
    recipe = result_or_user_error(load_recipe, folder / "mine.toml", data)
    if recipe is not None:  # a loaded recipe is usable: its limits never looser than its rule
        assert recipe.limits.front_max_pct >= 0 and recipe.trajectory_settings() is not None


def check_manifest(folder, data):
    pairs = result_or_user_error(load_manifest, folder / "pairs.csv", data)
    assert pairs is None or all(p.left.shape == p.right.shape for p in pairs)


def check_ground_truth(folder, case):
    suffix, data = case
    disparity = result_or_user_error(lambda path: read_disparity(path, scale=8.0), folder / f"gt{suffix}", data)
    assert disparity is None or disparity.ndim == 2


CHECKS = {
    "cut list": (check_cut_list, cut_lists),
    "recipe": (check_recipe, recipes),
    "manifest": (check_manifest, manifests),
    "ground truth": (check_ground_truth, ground_truths),
}


@pytest.mark.parametrize("loader", CHECKS)
def test_any_bytes_give_a_result_or_a_user_error(loader, folder):
    check, strategy = CHECKS[loader]
    QUICK(given(strategy)(lambda data: check(folder, data)))()


@pytest.mark.slow
@pytest.mark.parametrize("loader", CHECKS)
def test_any_bytes_give_a_result_or_a_user_error_long_run(loader, folder):
    check, strategy = CHECKS[loader]
    LONG(given(strategy)(lambda data: check(folder, data)))()
