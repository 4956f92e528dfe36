"""The QC eye signals (motion.py) measured in a process of their own for films of a minute or more.

Their motion estimate is about 5 ms of CPU a 1080p frame in some fifty short OpenCV calls, each of which gives up
and takes back the interpreter lock that the decoder's and the matcher's threads also need; in a process of its
own it runs beside them (docs/benchmarks.md, Film speed). The process is ``python -m comfortkit.qc.signals_process``:
it reads each frame's two small luma views from its standard input (about 170 KB a 1080p frame), runs the same
``EyeSignals`` on them and writes ``record()`` as JSON when the input ends, so the values are those the views
thread would measure. It starts in its own session (Ctrl-C is the analysis' to handle) and ends when its input is
closed, also when the analysing process is killed. Shorter clips keep the signals on the views thread, where a
process would cost more to start than it saves.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import struct
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import BinaryIO

import cv2
import numpy as np

from comfortkit.qc.motion import EyeSignals

SIGNALS_PROCESS_MIN_S = 60.0
"""Films at least this long (s) measure their eye signals in a process of their own."""
PIPE_BYTES = 1 << 20
"""The input pipe's buffer asked for (Linux's default limit for an unprivileged process): six 1080p frames."""
STEADY_MALLOC = {"MALLOC_MMAP_THRESHOLD_": str(16 << 20), "MALLOC_TRIM_THRESHOLD_": str(128 << 20)}
"""glibc's allocator kept from handing each frame's few 100 KB arrays back to the kernel and faulting them in again
(a third of the process' CPU time without; other C libraries ignore these)."""
FRAME_HEADER = struct.Struct("<qii")
"""A frame's index, then its views' height and width (px); index -1 ends the input."""


class EyeSignalsProcess:
    """``EyeSignals`` run in a process of its own: ``feed`` sends the views, ``record`` waits for the result."""

    def __init__(self, eye_width_px: int, eye_height_px: int):
        self._process = subprocess.Popen(
            [sys.executable, "-m", "comfortkit.qc.signals_process", str(eye_width_px), str(eye_height_px)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
            env={**os.environ, **STEADY_MALLOC},
        )
        with contextlib.suppress(OSError, AttributeError):  # Linux: room for a few frames, so jitter does not stall
            fcntl.fcntl(self._process.stdin.fileno(), fcntl.F_SETPIPE_SZ, PIPE_BYTES)  # type: ignore[union-attr]
        self._lost = False

    def feed(self, index: int, left_s: np.ndarray, right_s: np.ndarray) -> None:
        """As ``EyeSignals.feed`` (8-bit views of one size); a process that has stopped is reported by ``record``."""
        if self._lost:
            return
        assert self._process.stdin is not None
        try:
            self._process.stdin.write(FRAME_HEADER.pack(index, *left_s.shape))
            self._process.stdin.write(np.ascontiguousarray(left_s).data)
            self._process.stdin.write(np.ascontiguousarray(right_s).data)
        except OSError:  # the process stopped: record() says why
            self._lost = True

    def record(self) -> dict:
        """``EyeSignals.record()`` of every frame fed; RuntimeError if the process failed."""
        try:
            ending = FRAME_HEADER.pack(-1, 0, 0)
            output, errors = self._process.communicate(None if self._lost else ending)
        except OSError:
            output, errors = b"", b""
        if self._process.returncode != 0 or not output:
            reason = errors.decode(errors="replace").strip().splitlines()[-1:] or [f"exit {self._process.returncode}"]
            raise RuntimeError(f"The eye-signals process failed: {reason[0]}")
        return json.loads(output)

    def close(self) -> None:
        """Ends the process (at once if it is still measuring: the analysis is being left)."""
        if self._process.poll() is None:
            self._process.kill()
        self._process.communicate()


@contextmanager
def eye_signals(eye_width_px: int, eye_height_px: int, duration_s: float) -> Iterator[EyeSignals | EyeSignalsProcess]:
    """The eye signals of a film ``duration_s`` long: in a process of its own from SIGNALS_PROCESS_MIN_S, else on
    the caller's threads; the process is ended when the block is left."""
    if duration_s < SIGNALS_PROCESS_MIN_S:
        yield EyeSignals(eye_width_px, eye_height_px)
        return
    measuring = EyeSignalsProcess(eye_width_px, eye_height_px)
    try:
        yield measuring
    finally:
        measuring.close()


def serve(frames: BinaryIO, eye_width_px: int, eye_height_px: int) -> dict:
    """The process' work: every frame of ``frames`` (FRAME_HEADER, then the left and the right view) fed to
    EyeSignals, up to the ending header; the record."""
    signals = EyeSignals(eye_width_px, eye_height_px)
    while True:
        header = frames.read(FRAME_HEADER.size)
        if len(header) < FRAME_HEADER.size:
            raise EOFError("the analysis closed the input before its end")
        index, height, width = FRAME_HEADER.unpack(header)
        if index < 0:
            return signals.record()
        size = height * width
        views = frames.read(2 * size)
        if len(views) < 2 * size:
            raise EOFError("the analysis closed the input within a frame")
        both = np.frombuffer(views, np.uint8).reshape(2, height, width)
        signals.feed(index, both[0], both[1])


if __name__ == "__main__":
    cv2.setNumThreads(1)  # one core's work in small calls: OpenCV's thread pool would only add its hand-offs
    sys.stdout.write(json.dumps(serve(sys.stdin.buffer, int(sys.argv[1]), int(sys.argv[2]))))
