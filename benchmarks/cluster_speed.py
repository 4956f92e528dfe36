"""Segments on workers: one process vs 2 local worker processes vs a 2-worker Dask LocalCluster, on a many-shot film.

    python benchmarks/cluster_speed.py [--shots 24 | --film FILM] [--out benchmarks/results]

writes cluster_speed_<shots>shots.md/.json (with --film: cluster_speed_<film stem>.md/.json).

The film: ``--shots`` 2 s shots cycling through the shipped Middlebury pairs, 960x540 per eye half-SBS
H.264 with film grain and a keyframe every 2 s (as delivered films have), kept in benchmarks/.clips.
Timed on the same file with an empty cache each time, in this order: the single pass (`comfort analyze`),
`--workers 2` (segments.SegmentedDecode on a process pool) and `--scheduler` on a 2-process LocalCluster
(started beforehand, its start-up timed apart). Every run's decode record and shots are checked equal to
the single pass's. Peak RSS, to show a worker's memory is bounded by its segment, not the film: of the
single pass's process and of each Dask worker, idle and after the run (getrusage ru_maxrss), of each pool
worker process (its kernel high-water mark VmHWM, read every 0.1 s) and of the pool's client (this process).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import platform
import resource
import shutil
import tempfile
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from comfortkit.analysis.decode_record import DecodeRecord
from comfortkit.analysis.run import analyze
from comfortkit.analysis.segment_plan import plan_segments, segment_count
from comfortkit.analysis.segments import SegmentedDecode
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.groundtruth.synth import ShotSpec, generate_clip
from comfortkit.io.open import open_stereo

HERE = Path(__file__).resolve().parent
PAIRS = ("tsukuba", "venus", "teddy")


def make_film(shots: int) -> Path:
    path = HERE / ".clips" / f"film_{shots}shots_hsbs_540p.mp4"
    if not path.exists():
        specs = [ShotSpec(PAIRS[i % len(PAIRS)], 48, 10.0 + 3.0 * (i % 7)) for i in range(shots)]
        generate_clip(path, specs, eye_width_px=960, eye_height_px=540, crf=18, grain_sigma=2.0, keyframe_interval=48)
    return path


def timed_run(film: Path, cache: Path, decode_pass=None) -> tuple[float, DecodeRecord, list]:
    start = time.perf_counter()
    result = analyze(film, AnalysisSettings(cache_root=cache), decode_pass=decode_pass)
    return (
        time.perf_counter() - start,
        result.cache.load_decode(),
        [(s.start_frame, s.end_frame, s.verdict) for s in result.shots],
    )


def single_pass_in_child(film: Path, cache: Path) -> tuple[float, dict, list, float]:
    """The single pass in a fresh process, with that process's peak RSS (MiB)."""
    elapsed, decode, shots = timed_run(film, cache)
    return elapsed, decode, shots, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def high_water_mib(pid: int) -> float:
    """The process's peak RSS so far (MiB): the kernel's high-water mark, VmHWM in /proc/PID/status."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return 0.0


def pool_worker_peaks_mib(run):
    """``run()``'s result and each pool worker's peak RSS (MiB; the children of this process's forkserver,
    their VmHWM read every 0.1 s while they live, so only growth in a worker's last 0.1 s is missed)."""
    import psutil

    peaks: dict[int, float] = {}
    done = threading.Event()

    def sample() -> None:
        while not done.wait(0.1):
            for server in psutil.Process().children():
                try:
                    if "forkserver" in " ".join(server.cmdline()):
                        for worker in server.children():
                            peaks[worker.pid] = max(peaks.get(worker.pid, 0.0), high_water_mib(worker.pid))
                except (psutil.Error, OSError):
                    pass  # gone while looked at

    sampler = threading.Thread(target=sample)
    sampler.start()
    try:
        return run(), sorted(peaks.values())
    finally:
        done.set()
        sampler.join()


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--shots", type=int, default=24)
    parser.add_argument(
        "--film", type=Path, help="time this film instead (e.g. film_speed.py's 1080p ones in benchmarks/.clips)"
    )
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args()
    if args.film is not None:
        film = args.film
    else:
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("forkserver")) as maker:
            film = maker.submit(make_film, args.shots).result()  # not here: this process's peak RSS is the client's
    load_before = " ".join(open("/proc/loadavg").read().split()[:3])
    scratch = Path(tempfile.mkdtemp(prefix="comfortkit-cluster-bench-"))
    try:
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("forkserver")) as one:
            single_s, single_decode, single_shots, single_rss = one.submit(
                single_pass_in_child, film, scratch / "single"
            ).result()
        (pool_s, pool_decode, pool_shots), pool_rss = pool_worker_peaks_mib(
            lambda: timed_run(film, scratch / "pool", SegmentedDecode(workers=2))
        )
        client_rss = peak_rss_mib()  # this process has run only the pool's client so far
        from distributed import Client, LocalCluster

        start = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
            with Client(cluster.scheduler_address, set_as_default=False) as client:
                idle_rss = sorted(client.run(peak_rss_mib).values())
                startup_s = time.perf_counter() - start
                dask_s, dask_decode, dask_shots = timed_run(
                    film, scratch / "dask", SegmentedDecode(scheduler=cluster.scheduler_address)
                )
                dask_rss = sorted(client.run(peak_rss_mib).values())
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    assert pool_decode == single_decode and dask_decode == single_decode, "segments differ from the single pass"
    assert pool_shots == single_shots and dask_shots == single_shots
    frames = single_decode.frame_count
    segments = plan_segments(open_stereo(film), segment_count(open_stereo(film), 2))
    numbers = {
        "film": film.name,
        "frames": frames,
        "duration_s": frames / 24.0,
        "shots_found": len(single_shots),
        "segments_for_2_workers": len(segments),
        "segment_frames": [segment.frame_count for segment in segments],
        "single_pass_s": round(single_s, 2),
        "workers_2_s": round(pool_s, 2),
        "local_cluster_2_s": round(dask_s, 2),
        "local_cluster_startup_s": round(startup_s, 2),
        "single_over_workers_2": round(single_s / pool_s, 2),
        "single_over_local_cluster_2": round(single_s / dask_s, 2),
        "peak_rss_single_pass_mib": round(single_rss),
        "peak_rss_pool_workers_mib": [round(v) for v in pool_rss],
        "peak_rss_pool_client_mib": round(client_rss),
        "peak_rss_dask_workers_idle_mib": [round(v) for v in idle_rss],
        "peak_rss_dask_workers_mib": [round(v) for v in dask_rss],
        "load_average_1_5_15": load_before + " / " + " ".join(open("/proc/loadavg").read().split()[:3]),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores shared with other sessions, "
        f"{platform.python_implementation()} "
        f"{platform.python_version()}, no GPU",
    }
    args.out.mkdir(parents=True, exist_ok=True)
    name = f"cluster_speed_{film.stem}" if args.film else f"cluster_speed_{args.shots}shots"
    (args.out / f"{name}.json").write_text(json.dumps(numbers, indent=2) + "\n")
    lines = [
        "# Segments on workers (benchmarks/cluster_speed.py)",
        "",
        f"Film: {film.name}, {frames} frames ({frames / 24:.0f} s at 24 fps), {len(single_shots)} shots, "
        f"{open_stereo(film).eye_width_px}x{open_stereo(film).eye_height_px} per eye half-SBS. "
        f"Default analysis settings, empty cache each run. Machine: {numbers['machine']}.",
        "",
        "| run | seconds | single pass / run |",
        "|---|---|---|",
        f"| single pass (one process) | {single_s:.2f} | 1.00 |",
        f"| --workers 2 (process pool, {len(segments)} segments) | {pool_s:.2f} | {single_s / pool_s:.2f} |",
        f"| --scheduler: 2-worker LocalCluster (start-up {startup_s:.1f} s not counted) | {dask_s:.2f} "
        f"| {single_s / dask_s:.2f} |",
        "",
        "Outputs: decode record (frame times, cuts, eye signals) and shots of both segmented runs equal the "
        "single pass's.",
        "",
        f"Peak RSS (MiB) with segments of {min(numbers['segment_frames'])}–{max(numbers['segment_frames'])} "
        f"of the film's {frames} frames: single pass {numbers['peak_rss_single_pass_mib']}; "
        f"pool workers {numbers['peak_rss_pool_workers_mib']} (their client {numbers['peak_rss_pool_client_mib']}); "
        f"Dask workers {numbers['peak_rss_dask_workers_mib']} "
        f"({numbers['peak_rss_dask_workers_idle_mib']} once started, before any segment).",
        "",
        f"Load average (1/5/15 min) before / after: {numbers['load_average_1_5_15']}.",
        "",
    ]
    (args.out / f"{name}.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
