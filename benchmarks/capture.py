"""Benchmark the capture readers on the sample exports, and the rigid fit against Motive.

Prints, for every file in ``tests/data/capture/``: its detected format, frames,
markers, missing samples (marker-frames with no reading) and the reader's wall time
(median of ``--runs`` runs). Then, on the Motive 1.23 take, the difference between
the project's rigid-body fit and the pose Motive exported (RMS and max, mm and
degrees), fitting the reconstructed markers and, as a check of conventions, Motive's
own rigid-body marker positions.

Usage: ``python benchmarks/capture.py [--runs 5]``
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from peginhole.capture import check_rigid_fit, read_capture

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "capture"
MOTIVE_TAKE = DATA / "motive-1.23-rigid-body-m.csv"


def _time_reader(path: Path, runs: int) -> tuple[float, object]:
    times, capture = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        capture = read_capture(path)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), capture


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="reads per file (median taken)")
    args = parser.parse_args()
    print(f"{'file':<32} {'format':<8} {'frames':>6} {'markers':>7} {'missing':>8} "
          f"{'read (ms)':>9}")
    for path in sorted(p for p in DATA.iterdir() if p.suffix in (".csv", ".c3d")):
        wall, cap = _time_reader(path, args.runs)
        print(f"{path.name:<32} {cap.format:<8} {len(cap.time):>6} {len(cap.labels):>7} "
              f"{int(cap.missing.sum()):>8} {1e3 * wall:>9.2f}")
    print(f"\nrigid fit vs Motive's pose, {MOTIVE_TAKE.name}:")
    for markers in ("measured", "rigid_body"):
        s = check_rigid_fit(MOTIVE_TAKE, markers=markers).summary()
        print(f"  {markers:<10} ({s['frames']} frames) position RMS {s['position_rms_mm']:.4f} "
              f"mm, max {s['position_max_mm']:.4f} mm | rotation RMS "
              f"{s['rotation_rms_deg']:.4f} deg, max {s['rotation_max_deg']:.4f} deg")


if __name__ == "__main__":
    main()
