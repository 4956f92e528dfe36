"""On-disk cache of per-frame analysis, keyed by the input file and every setting that changes it.

One small .npz per analysed frame (statistics, a thumbnail and a coarse disparity map), and a
record of the decode (cuts, frame count, errors) once a pass has finished, so an interrupted
run resumes and ``reposition``/``report`` reuse ``analyze``. Each file is written atomically.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from collections.abc import Iterator
from dataclasses import asdict
from pathlib import Path

import numpy as np

from comfortkit.analysis.decode_record import DecodeRecord
from comfortkit.analysis.statistics import from_source
from comfortkit.comfort.frame_stats import FrameStats
from comfortkit.errors import UserError
from comfortkit.qc.frame import FrameQC
from comfortkit.runtime.writing import atomic_path, write_text_atomic

CACHE_FORMAT = 9
"""3: frames carry the between-the-eyes QC measures (qc/frame.py), the decode record the eye signals;
4: the QC measures carry the per-channel colour fit (qc/colour.py) that ``correct.colour`` applies;
5: histograms are kept trimmed to their occupied bins (comfort/histograms.py);
6: frames carry ``measured_frame``, the frame matched for them (sampling.py: held frames);
7: the eye signals carry each eye's 2-D motion from anti-aliased views (qc/motion.py);
8: pictures taller than 540 rows give the eye signals and the sampler views of about 270 rows (qc/motion.py);
9: pictures of 540 rows and more give views of about 180 rows, and each frame pair's motion starts from the
previous pair's (qc/motion.py)."""


def default_cache_root() -> Path:
    """``$COMFORTKIT_CACHE_DIR``, else ``$XDG_CACHE_HOME/comfortkit``, else ``~/.cache/comfortkit``."""
    if os.environ.get("COMFORTKIT_CACHE_DIR"):
        return Path(os.environ["COMFORTKIT_CACHE_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "comfortkit"


def file_identity(path: Path) -> dict:
    """What identifies a file's content cheaply: resolved path, size and modification time (ns)."""
    stat = path.stat()
    return {"path": str(path.resolve()), "size": stat.st_size, "mtime_ns": stat.st_mtime_ns}


def prepare_cache_root(root: Path | None) -> Path:
    """Create the cache folder (``root`` or the default) and prove a file can be written there, or say why not."""
    root = Path(root) if root is not None else default_cache_root()
    with _writing_cache(root):
        root.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=root, prefix=".write-test-"):
            pass
    return root


@contextlib.contextmanager
def _writing_cache(root: Path) -> Iterator[None]:
    """An OSError while writing the cache (read-only, full, forbidden, a file in the way) as one sentence."""
    try:
        yield
    except OSError as error:
        raise UserError(
            f"Cannot write the analysis cache in '{root}' ({error.strerror or error}); "
            f"choose another folder with --cache-dir (or $COMFORTKIT_CACHE_DIR)."
        ) from None


class AnalysisCache:
    """The cache folder of one (input, settings) key."""

    def __init__(self, root: Path, key: dict):
        text = json.dumps({"format": CACHE_FORMAT, **key}, sort_keys=True, default=str)
        self.root = Path(root)
        self.folder = self.root / hashlib.sha256(text.encode()).hexdigest()[:20]
        with _writing_cache(self.root):
            self.folder.mkdir(parents=True, exist_ok=True)
            key_file = self.folder / "key.json"
            if not key_file.exists():
                write_text_atomic(key_file, text)

    def _frame_path(self, index: int) -> Path:
        return self.folder / f"frame_{index:07d}.npz"

    def store_frame(
        self, stats: FrameStats, thumbnail_rgb: np.ndarray, disparity_pct: np.ndarray, qc: FrameQC | None = None
    ) -> None:
        """Keep a frame's statistics, a small left view, its coarse disparity (%W, NaN invalid) and its QC measures."""
        scalars = {s.name: getattr(stats, s.name) for s in from_source("key", "depth")}
        with _writing_cache(self.root), atomic_path(self._frame_path(stats.frame)) as temporary:
            with open(temporary, "wb") as f:
                np.savez(
                    f,
                    scalars=json.dumps(scalars),
                    histogram=stats.histogram,
                    histogram_first_bin=stats.histogram_first_bin,
                    thumbnail=thumbnail_rgb,
                    disparity_pct=disparity_pct.astype(np.float16),
                    qc=json.dumps(asdict(qc) if qc else None),
                )

    def load_frame(self, index: int, with_qc: bool) -> tuple[FrameStats, FrameQC | None] | None:
        """A frame's statistics and (``with_qc``) QC measures; None if it is not cached (or damaged, or lacks
        the QC)."""
        path = self._frame_path(index)
        if not path.exists():
            return None
        try:
            with np.load(path) as data:
                stats = FrameStats(
                    **json.loads(str(data["scalars"])),
                    histogram_first_bin=int(data["histogram_first_bin"]),
                    histogram=data["histogram"],
                )
                qc = json.loads(str(data["qc"])) if with_qc else None
        except (OSError, ValueError, KeyError, TypeError):
            return None  # a damaged entry is recomputed
        if with_qc and not qc:
            return None
        # JSON gave the colour fit as a list
        return stats, FrameQC(**qc | {"colour_fit": tuple(qc.get("colour_fit", ()))}) if qc else None

    def load_preview(self, index: int) -> tuple[np.ndarray, np.ndarray] | None:
        """(thumbnail RGB, disparity %W float32 with NaN) of an analysed frame."""
        path = self._frame_path(index)
        if not path.exists():
            return None
        with np.load(path) as data:
            return data["thumbnail"], data["disparity_pct"].astype(np.float32)

    def store_decode(self, record: DecodeRecord) -> None:
        """The outcome of a whole decode pass."""
        with _writing_cache(self.root):
            write_text_atomic(self.folder / "decode.json", record.to_json())

    def store_segment(self, name: str, record: dict) -> None:
        """One finished segment's share of the decode record (segments.py), so a rerun skips it."""
        with _writing_cache(self.root):
            write_text_atomic(self.folder / f"{name}.json", json.dumps(record))

    def load_segment(self, name: str) -> dict | None:
        path = self.folder / f"{name}.json"
        return json.loads(path.read_text()) if path.exists() else None

    def load_decode(self) -> DecodeRecord | None:
        """The decode pass of this key, None if there was none yet (or this version cannot read it)."""
        path = self.folder / "decode.json"
        return DecodeRecord.from_json(path.read_text()) if path.exists() else None
