"""On-disk cache of per-frame analysis, keyed by the input file and every setting that changes it.

One small .npz per analysed frame (statistics, a thumbnail and a coarse disparity map), and a
record of the decode (cuts, frame count, errors) once a pass has finished, so an interrupted
run resumes and ``reposition``/``report`` reuse ``analyze``. Each file is written atomically.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from comfortkit.comfort.frame_stats import FrameStats
from comfortkit.writing import atomic_path, write_text_atomic

CACHE_FORMAT = 2


def default_cache_root() -> Path:
    """``$COMFORTKIT_CACHE_DIR``, else ``$XDG_CACHE_HOME/comfortkit``, else ``~/.cache/comfortkit``."""
    if os.environ.get("COMFORTKIT_CACHE_DIR"):
        return Path(os.environ["COMFORTKIT_CACHE_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "comfortkit"


def file_identity(path: Path) -> dict:
    """What identifies a file's content cheaply: resolved path, size and modification time (ns)."""
    stat = path.stat()
    return {"path": str(path.resolve()), "size": stat.st_size, "mtime_ns": stat.st_mtime_ns}


class AnalysisCache:
    """The cache folder of one (input, settings) key."""

    def __init__(self, root: Path, key: dict):
        text = json.dumps({"format": CACHE_FORMAT, **key}, sort_keys=True, default=str)
        self.folder = Path(root) / hashlib.sha256(text.encode()).hexdigest()[:20]
        self.folder.mkdir(parents=True, exist_ok=True)
        key_file = self.folder / "key.json"
        if not key_file.exists():
            write_text_atomic(key_file, text)

    def _frame_path(self, index: int) -> Path:
        return self.folder / f"frame_{index:07d}.npz"

    def store_frame(self, stats: FrameStats, thumbnail_rgb: np.ndarray, disparity_pct: np.ndarray) -> None:
        """Keep a frame's statistics, a small left view and its coarse disparity (%W, NaN invalid)."""
        scalars = {name: getattr(stats, name) for name in FrameStats.scalar_fields()}
        with atomic_path(self._frame_path(stats.frame)) as temporary:
            with open(temporary, "wb") as f:
                np.savez(f, scalars=json.dumps(scalars), histogram=stats.histogram,
                         thumbnail=thumbnail_rgb, disparity_pct=disparity_pct.astype(np.float16))

    def load_frame(self, index: int) -> FrameStats | None:
        path = self._frame_path(index)
        if not path.exists():
            return None
        try:
            with np.load(path) as data:
                scalars = json.loads(str(data["scalars"]))
                return FrameStats.create(*(scalars[name] for name in FrameStats.scalar_fields()), histogram=data["histogram"])
        except (OSError, ValueError, KeyError):
            return None  # a damaged entry is recomputed

    def load_preview(self, index: int) -> tuple[np.ndarray, np.ndarray] | None:
        """(thumbnail RGB, disparity %W float32 with NaN) of an analysed frame."""
        path = self._frame_path(index)
        if not path.exists():
            return None
        with np.load(path) as data:
            return data["thumbnail"], data["disparity_pct"].astype(np.float32)

    def store_decode(self, record: dict) -> None:
        """The outcome of a whole decode pass: frame count, cut frames, decode errors, missing frames."""
        write_text_atomic(self.folder / "decode.json", json.dumps(record))

    def load_decode(self) -> dict | None:
        path = self.folder / "decode.json"
        return json.loads(path.read_text()) if path.exists() else None

