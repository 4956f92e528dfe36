"""What the speed benchmarks share: the decode-only baseline and the machine's load."""

from __future__ import annotations

import time
from pathlib import Path

import av


def decode_seconds(path: Path, to_rgb: bool) -> tuple[float, int]:
    """Seconds to decode every frame of ``path`` with PyAV, threaded as the pipeline decodes (each frame converted
    to RGB if ``to_rgb``), and the frame count."""
    start = time.perf_counter()
    count = 0
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        stream.thread_type = "AUTO"
        for frame in container.decode(stream):
            if to_rgb:
                frame.to_ndarray(format="rgb24")
            count += 1
    return time.perf_counter() - start, count


def load_average() -> str:
    """The 1, 5 and 15 minute load averages, as /proc/loadavg gives them."""
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])
