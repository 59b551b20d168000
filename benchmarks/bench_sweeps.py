"""Sweep benchmarks: a 16-point sweep serially and on a 2-worker LocalCluster (parallel efficiency),
the scheduler's overhead per task (trivial tasks, and from the sweep's task timings), and what one
point costs in memory and time. The machine has 2 cores shared with others: the load average is
reported with the figures (docs/sweeps.md).

Serial: the points one after the other in a fresh process with one BLAS thread (as the workers run),
after one warm-up point (numba kernels loaded, wheelset model read). Parallel: the same points through
run_sweep on 2 warmed-up workers. Efficiency = serial time / (2 x parallel time). Serial and parallel
runs alternate and the best of each is kept. The sweep's own overhead is read from the task stream:
the idle gap between consecutive tasks on a worker.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

SPEEDS_KMH = (140.0, 160.0, 180.0, 200.0)
WAVELENGTHS = (0.04, 0.05, 0.06, 0.08)          # all on the 8-bay ring
AMPLITUDE = 10e-6
LEAD_IN = 1.0
TRIVIAL_TASKS = 2000

_SERIAL = r"""
import json, resource, sys, time
def rss_mb():
    with open("/proc/self/status") as fh:
        return next(int(l.split()[1]) for l in fh if l.startswith("VmRSS")) / 1024
from corrcore.sweeps import SweepSpec, compute_point
spec = SweepSpec.from_json(sys.argv[1])
rss_imported = rss_mb()
t0 = time.perf_counter()
warm = compute_point(spec, 0, 0)
warm_s = time.perf_counter() - t0
rss_warm = rss_mb()
peak_warm = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
t0 = time.perf_counter()
seconds = [compute_point(spec, i, j)["seconds"] for i in range(spec.shape[0]) for j in range(spec.shape[1])]
total = time.perf_counter() - t0
print(json.dumps({"total": total, "seconds": seconds, "first_point": warm_s, "rss_imported_mb": rss_imported,
                  "rss_after_point_mb": rss_warm, "peak_first_point_mb": peak_warm,
                  "peak_all_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


_ONE_POINT = r"""
import dataclasses, json, resource, sys, time
def rss_mb():
    with open("/proc/self/status") as fh:
        return next(int(l.split()[1]) for l in fh if l.startswith("VmRSS")) / 1024
from corrcore.sweeps import SweepSpec, compute_point
spec = SweepSpec.from_json(sys.argv[1])
# kernels and the wheelset model loaded by a short point on the smallest ring (8 bays, no lead-in)
compute_point(dataclasses.replace(spec, wavelengths=(0.05,), bays=8, lead_in=0.0))
before = rss_mb()
out = compute_point(spec)
print(json.dumps({"seconds": out["seconds"], "rss_before_mb": before, "error": out["error"],
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def _one_point(spec) -> dict:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", _ONE_POINT, spec.to_json()], capture_output=True, text=True, env=env,
                         check=True)
    return json.loads(out.stdout)


def _spec():
    from corrcore.sweeps import SweepSpec
    from corrcore.track import TrackParameters
    from corrcore.units import KMH
    return SweepSpec(speeds=tuple(v * KMH for v in SPEEDS_KMH), wavelengths=WAVELENGTHS, amplitude=AMPLITUDE,
                     lead_in=LEAD_IN, track=TrackParameters().to_dict())


def _serial(spec) -> dict:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", _SERIAL, spec.to_json()], capture_output=True, text=True, env=env,
                         check=True)
    return json.loads(out.stdout)


def _noop(x):
    return x


def _trivial_overhead(client) -> tuple[float, float]:
    """(ms per trivial task at full throughput, ms per task one at a time: submit, run, result)."""
    from distributed import as_completed
    client.gather(client.map(_noop, range(50), pure=False))           # warm the path
    t0 = time.perf_counter()
    for _ in as_completed(client.map(_noop, range(TRIVIAL_TASKS), pure=False)):
        pass
    bulk = (time.perf_counter() - t0) / TRIVIAL_TASKS
    t0 = time.perf_counter()
    for i in range(100):
        client.submit(_noop, i, pure=False).result()
    single = (time.perf_counter() - t0) / 100
    return 1e3 * bulk, 1e3 * single


def _gaps(task_stream) -> list[float]:
    """Idle time between consecutive tasks on the same worker (s), from the task stream's compute spans."""
    spans = {}
    for task in task_stream:
        for ss in task["startstops"]:
            if ss["action"] == "compute":
                spans.setdefault(task["worker"], []).append((ss["start"], ss["stop"]))
    gaps = []
    for items in spans.values():
        items.sort()
        gaps += [b[0] - a[1] for a, b in zip(items[:-1], items[1:])]
    return gaps


def run(repeat: int = 2):
    """Serial and parallel runs alternate ``repeat`` times; the best of each is kept (the machine is shared)."""
    from distributed import Client, get_task_stream

    from corrcore.sweeps import compute_point, local_cluster, run_sweep

    spec = _spec()
    n = spec.size
    yield "load average at start, 1 min", os.getloadavg()[0], "on 2 cores"
    cluster = local_cluster(2)
    client = Client(cluster)
    serial, parallel, busy, gaps, ends = [], [], [], [], []
    try:
        client.run(compute_point, spec.point(0, 0))                    # warm every worker
        with tempfile.TemporaryDirectory() as tmp:                     # and this process (xarray, h5netcdf)
            run_sweep(spec.point(0, 0), os.path.join(tmp, "warm.nc"), client)
        for _ in range(repeat):
            serial.append(_serial(spec))
            with tempfile.TemporaryDirectory() as tmp, get_task_stream(client) as ts:
                t0, w0 = time.perf_counter(), time.time()
                ds = run_sweep(spec, os.path.join(tmp, "bench.nc"), client)
                parallel.append(time.perf_counter() - t0)
                w1 = time.time()
            busy.append(float(ds["seconds"].sum()))
            gaps += _gaps(ts.data)
            spans = [ss for task in ts.data for ss in task["startstops"] if ss["action"] == "compute"]
            ends.append((min(ss["start"] for ss in spans) - w0, w1 - max(ss["stop"] for ss in spans)))
        bulk, single = _trivial_overhead(client)
    finally:
        client.close()
        cluster.close()
    best = min(serial, key=lambda r: r["total"])
    t_serial, t_parallel = best["total"], min(parallel)
    k = parallel.index(t_parallel)
    yield f"sweep of {n} points serially (one process, one BLAS thread), best of {repeat}", t_serial, "s"
    yield "one point (8 bays, 1 ring of lead-in + 1 passage, 140-200 km/h) mean, serial", t_serial / n, "s"
    yield "first point of a fresh process (kernels and model loaded)", best["first_point"], "s"
    yield "process memory: imported", best["rss_imported_mb"], "MB"
    yield "process memory: after one point (model, track, kernels)", best["rss_after_point_mb"], "MB"
    yield "process memory: peak over the sweep", best["peak_all_mb"], "MB"
    yield f"sweep of {n} points on 2 local workers (run_sweep, file written), best of {repeat}", t_parallel, "s"
    yield "parallel efficiency, 2 workers: serial / (2 x parallel) (target >= 80 %)", \
        100 * t_serial / (2 * t_parallel), "%"
    yield "workers busy in points: sum of point times / (2 x parallel)", 100 * busy[k] / (2 * t_parallel), "%"
    yield "point time on the workers over serial (contention)", busy[k] / t_serial, "x"
    yield "from the call to the first task's start (checks, Dataset, submit)", ends[k][0], "s"
    yield "from the last task's end to the return (last answer, file written)", ends[k][1], "s"
    yield "idle gap between consecutive tasks on a worker, mean (task stream)", 1e3 * sum(gaps) / len(gaps), "ms"
    yield "idle gap between consecutive tasks on a worker, max", 1e3 * max(gaps), "ms"
    yield f"scheduler overhead per trivial task, {TRIVIAL_TASKS} at once (target < 50 ms)", bulk, "ms"
    yield "round trip of one trivial task (submit, run, result)", single, "ms"
    import dataclasses
    for bays, lam in ((8, 0.05), (40, 0.1)):
        one = _one_point(dataclasses.replace(spec, speeds=(200 / 3.6,), wavelengths=(lam,), bays=bays))
        yield f"one point on a {bays}-bay ring (200 km/h, {lam} m, 1 ring of lead-in + 1 passage): time", \
            one["seconds"], "s"
        yield f"one point on a {bays}-bay ring: process memory before it (after a short 8-bay point)", \
            one["rss_before_mb"], "MB"
        yield f"one point on a {bays}-bay ring: peak process memory", one["peak_mb"], "MB"
    yield "load average at end, 1 min", os.getloadavg()[0], "on 2 cores"
