"""Benchmark: exact DTW of a 36,000-frame drive to 3,000 route points, and pin re-solves.

Prints time and memory of navviz's pruned exact DTW, and in the same run the reference
dtaidistance (C, full matrix: ``warping_paths_fast`` + ``best_path``; its window is
measured from the diagonal, so with 36,000 x 3,000 no window short of the full matrix
holds the path; depending on the version its C path sums squared Euclidean distances,
so both costs are printed for both paths and the script says which one its distance is)
and the ratio.

    .venv/bin/python bench/bench_dtw.py [--frames 36000] [--points 3000] [--no-reference]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import time
import tracemalloc

import numpy as np

from navviz.route import Aligner, Pin, RoutePoints
from navviz.route.dtw import dtw


def synthetic(frames: int, points: int, seed: int = 1) -> tuple[np.ndarray, RoutePoints, np.ndarray]:
    """A curvy route of ``points`` points 2 m apart and a drive along it with stops, a
    lateral offset and 0.3 m noise: (trajectory (N, 2), route, true s (N,))."""
    rng = np.random.default_rng(seed)
    turn = np.zeros(points)
    for c in rng.choice(np.arange(20, points - 20), size=points // 60, replace=False):
        turn[c:c + 8] += rng.choice([-1, 1]) * (np.pi / 2) / 8
    heading = np.cumsum(turn)
    xy = np.concatenate([[[0.0, 0.0]], np.cumsum(2.0 * np.stack([np.cos(heading), np.sin(heading)], 1)[:-1], 0)])
    s_route = 2.0 * np.arange(points)
    route = RoutePoints(xy, xy.copy(), s_route, heading)
    speed = np.clip(1.0 + 0.8 * np.sin(np.arange(frames) / 37.0), 0.0, None)
    s = np.cumsum(speed)
    s = (s - s[0]) / (s[-1] - s[0]) * s_route[-1]
    h = np.interp(s, s_route, heading)
    traj = np.stack([np.interp(s, s_route, xy[:, 0]), np.interp(s, s_route, xy[:, 1])], 1)
    traj += 1.0 * np.stack([-np.sin(h), np.cos(h)], 1) + rng.normal(0, 0.3, traj.shape)
    return traj, route, s


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def timed(fn, repeat: int = 3):  # noqa: ANN001, ANN201
    """(median wall seconds, median CPU seconds of this process, traced numpy peak MB, result).
    The machine is shared: CPU seconds are what the call costs on one free core."""
    times, cpu = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        out = fn()
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return statistics.median(times), statistics.median(cpu), peak, out


def path_costs(a: np.ndarray, b: np.ndarray, pairs_i: np.ndarray, pairs_j: np.ndarray) -> tuple[float, float]:
    d = np.linalg.norm(a[pairs_i] - b[pairs_j], axis=1)
    return float(d.sum()), float(np.sqrt((d**2).sum()))


def cells_of(col_lo: np.ndarray, col_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rows = np.repeat(np.arange(len(col_lo)), col_hi - col_lo + 1)
    cols = np.concatenate([np.arange(lo, hi + 1) for lo, hi in zip(col_lo, col_hi)])
    return rows, cols


def bench_pins(traj: np.ndarray, route: RoutePoints, rng: np.random.Generator) -> None:
    aligner = Aligner(traj[:300], route)
    aligner.solve()  # compile
    t, c = time.perf_counter(), time.process_time()
    aligner = Aligner(traj, route)
    base = aligner.solve()
    print(f"Aligner first solve (forward + backward kept passes): {time.perf_counter() - t:.3f} s wall, "
          f"{time.process_time() - c:.3f} s CPU")
    n = len(traj)
    for label, shift in (("pin 2-6 m off the DTW answer", 1), ("pin 10 m off", 5), ("pin 20 m off", 10)):
        times, cpus, how = [], [], []
        for f in rng.integers(n // 10, n - n // 10, 8):
            aligner.set_pins([])
            aligner.solve()
            aligner.add_pin(Pin(int(f), int(base.route_index[f]) + shift + int(rng.integers(0, 3))))
            t0, c0 = time.perf_counter(), time.process_time()
            aligner.solve()
            times.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
            how.append("dp" if aligner.resolved_frames else "store")
        print(f"  re-solve, {label}: median {1e3 * statistics.median(times):.1f} ms wall "
              f"({1e3 * statistics.median(cpus):.1f} ms CPU), max {1e3 * max(times):.1f} ms "
              f"({how.count('store')}/{len(how)} answered from the kept passes)")
    aligner.set_pins([Pin(n // 2, int(base.route_index[n // 2]))])
    aligner.solve()
    times, cpus = [], []
    for k in range(6):  # a second pin: the rows between the two pins need a new DP
        f = n // 4 + 500 * k
        aligner.set_pins([Pin(n // 2, int(base.route_index[n // 2])), Pin(f, int(base.route_index[f]) + 1)])
        t0, c0 = time.perf_counter(), time.process_time()
        aligner.solve()
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    print(f"  re-solve, a second pin about {n // 4} frames from the first (new DP for the rows between): median "
          f"{1e3 * statistics.median(times):.1f} ms wall ({1e3 * statistics.median(cpus):.1f} ms CPU)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=36_000)
    ap.add_argument("--points", type=int, default=3_000)
    ap.add_argument("--no-reference", action="store_true", help="skip dtaidistance (it needs ~0.9 GB)")
    args = ap.parse_args()
    traj, route, _ = synthetic(args.frames, args.points)
    b = route.xy_m
    n, m = len(traj), len(b)
    dtw(traj[:200], b[:40])  # compile outside the timing
    print(f"problem: {n} frames x {m} route points = {n * m / 1e6:.0f} M cells")
    rss0 = peak_rss_mb()
    ours = {}
    for name, start, end in (("fixed ends", None, None), ("free ends", (0, m - 1), (0, m - 1))):
        sec, cpu, peak, r = timed(lambda s=start, e=end: dtw(traj, b, s, e))
        ours[name] = (sec, cpu, r)
        print(f"navviz dtw ({name}): {sec:.3f} s wall, {cpu:.3f} s CPU, cost {r.cost:.2f} m, "
              f"{r.cells / 1e6:.2f} M cells evaluated "
              f"({100 * r.cells / (n * m):.1f} %), {r.passes} pass(es), numpy peak {peak:.1f} MB")
    print(f"  process peak RSS grew {peak_rss_mb() - rss0:.1f} MB during our runs (peak {peak_rss_mb():.0f} MB "
          "including the interpreter, numpy and numba)")
    bench_pins(traj, route, np.random.default_rng(0))
    if args.no_reference:
        return
    from dtaidistance import dtw as dd
    from dtaidistance import dtw_ndim

    t, c = time.perf_counter(), time.process_time()
    dist_only = dtw_ndim.distance_fast(traj, b, inner_dist="euclidean")
    t_dist, c_dist = time.perf_counter() - t, time.process_time() - c
    t, c = time.perf_counter(), time.process_time()
    d, paths = dtw_ndim.warping_paths_fast(traj, b, inner_dist="euclidean")
    path = dd.best_path(paths)
    t_ref, c_ref = time.perf_counter() - t, time.process_time() - c
    del paths
    pi, pj = np.array(path).T
    ref_sum, ref_sq = path_costs(traj, b, pi, pj)
    oi, oj = cells_of(ours["fixed ends"][2].col_lo, ours["fixed ends"][2].col_hi)
    our_sum, our_sq = path_costs(traj, b, oi, oj)
    print(f"dtaidistance warping_paths_fast + best_path (C, full {8 * (n + 1) * (m + 1) / 2**20:.0f} MB matrix): "
          f"{t_ref:.3f} s wall, {c_ref:.3f} s CPU; distance_fast (no path): {t_dist:.3f} s wall, {c_dist:.3f} s CPU")
    kind = ("the sum of Euclidean distances" if abs(d - ref_sum) < 1e-6 * ref_sum else
            "sqrt of the sum of squared distances" if abs(d - ref_sq) < 1e-6 * ref_sq else "neither cost below")
    print(f"  its distance {d:.2f} is {kind} along its path (distance_fast {dist_only:.2f})")
    print(f"  sum of Euclidean distances: navviz path {our_sum:.2f} m, dtaidistance path {ref_sum:.2f} m "
          f"(navviz's is the optimum of this cost: {'ok' if our_sum <= ref_sum + 1e-6 else 'NOT OPTIMAL'})")
    print(f"  sqrt of sum of squares: navviz path {our_sq:.2f}, dtaidistance path {ref_sq:.2f}")
    sec, cpu = ours["fixed ends"][0], ours["fixed ends"][1]
    print(f"ratio dtaidistance / navviz (fixed ends, with path): {t_ref / sec:.1f}x wall, {c_ref / cpu:.1f}x CPU; "
          f"distance-only C / navviz: {t_dist / sec:.1f}x wall, {c_dist / cpu:.1f}x CPU")


if __name__ == "__main__":
    main()
