"""Benchmark of ``gripcad design``: evaluations/s, paper-scale extrapolation, where the time goes, pool and Dask.

Reference measured in the same run: the same candidates evaluated serially in this process.

* pool efficiency = serial time / (workers x pool time) on a CPU-bound batch of one generation's size;
* Dask per-generation overhead = (Dask - pool) wall per generation of near-free tasks, and on the CPU batch;
* the real pipeline (template + feasibility + grasps on E1 and F1), when its modules are installed: seconds
  per candidate split into CAD / checks / closing / metric / overhead, evaluations/s, and the extrapolated
  paper-scale run (E1 + F1, 175 generations x 45 candidates + 45 initial, 500 grasps, gravity) on 2 workers.

Usage: ``python scripts/bench_design.py [--quick]``. The last stdout line is one JSON object of headline figures.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one BLAS thread per process: the pool provides the parallelism
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402

import numpy as np  # noqa: E402

from gripcad.errors import FailureReason  # noqa: E402
from gripcad.optimise.candidate import CandidateResult, Timings  # noqa: E402

PAPER_GENERATIONS = 175
PAPER_POP = 45  # popsize 15 x 3 symmetric variables
PAPER_GRASPS = 500
TARGET_S = 15 * 60


@dataclass
class BusyProblem:
    """A CPU-bound stand-in candidate: sorts ``n`` seeded random numbers ``reps`` times (no BLAS threads)."""

    n: int = 200_000
    reps: int = 3
    names: tuple = ("a_mm", "b_mm", "c_mm")
    bounds: tuple = ((5.0, 100.0),) * 3
    quanta: tuple = (0.1,) * 3
    object_names: tuple = ("E1", "F1")
    metric: str = "gravity"

    def fingerprint(self):
        return {"busy": [self.n, self.reps]}

    def evaluate(self, xq) -> CandidateResult:
        t0 = time.perf_counter()
        rng = np.random.default_rng(int(1000 * float(np.sum(xq))))
        v = 0.0
        for _ in range(self.reps):
            v += float(np.sort(rng.random(self.n))[self.n // 2]) if self.n else 0.0
        return CandidateResult(x=tuple(float(a) for a in xq), names=self.names, objective=v, feasible=True,
                               penalty=0.0, reason=FailureReason.NONE, scores=(("E1", v),), top_k=(("E1", v),),
                               timings=Timings(total_s=time.perf_counter() - t0))


def _batch(n, seed):
    rng = np.random.default_rng(seed)
    return [np.round(rng.uniform(5, 100, size=3), 1) for _ in range(n)]


def _time_map(ex, xs, reps=1):
    t0 = time.perf_counter()
    for r in range(reps):
        ex.map([x + 0.1 * r for x in xs])  # distinct candidates every rep (no per-process cache hits)
    return (time.perf_counter() - t0) / reps


def bench_pool_and_dask(workers: int, quick: bool) -> dict:
    from gripcad.optimise.executors import DaskExecutor, PoolExecutor, SerialExecutor

    out = {}
    prob = BusyProblem(reps=8 if quick else 30)  # ~30 / ~110 ms per candidate (real ones take ~1 s)
    xs = _batch(PAPER_POP, 1)
    reps = 1 if quick else 3
    t_serial = _time_map(SerialExecutor(prob), xs, reps)
    pool = PoolExecutor(prob, workers)
    try:
        pool.map(xs[:workers])  # start the worker processes (spawn) outside the timing
        t_pool = _time_map(pool, [x + 50 for x in xs], reps)
    finally:
        pool.close()
    out["busy_candidate_ms"] = 1e3 * t_serial / len(xs)
    out["serial_generation_s"] = t_serial
    out["pool_generation_s"] = t_pool
    out["pool_speedup"] = t_serial / t_pool
    out["pool_efficiency"] = t_serial / (workers * t_pool)
    free = BusyProblem(n=0, reps=0)
    try:
        import distributed
    except ImportError:
        out["dask"] = "distributed not installed"
        return out
    gens = 3 if quick else 10
    pool = PoolExecutor(free, workers)
    try:
        pool.map(xs[:workers])
        t_pool_free = _time_map(pool, xs, gens)
    finally:
        pool.close()
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster, set_as_default=False) as client:
        ex = DaskExecutor(free, client)
        ex.map(xs[:workers])
        t_dask_free = _time_map(ex, [x + 20 for x in xs], gens)
        exb = DaskExecutor(prob, client)
        exb.map(xs[:workers])
        t_dask_busy = _time_map(exb, [x + 70 for x in xs], reps)
    out["dask_generation_free_s"] = t_dask_free
    out["pool_generation_free_s"] = t_pool_free
    out["dask_overhead_per_generation_s"] = t_dask_free - t_pool_free
    out["dask_generation_busy_s"] = t_dask_busy
    out["dask_efficiency"] = t_serial / (workers * t_dask_busy)
    return out


def bench_pipeline(quick: bool, egad_dir) -> dict:
    """Real candidates (baseline + random in-bounds ones) on E1 and F1; figures per candidate."""
    try:
        from gripcad.grasp import quality  # noqa: F401
        from gripcad.objects import load_object
        from gripcad.optimise.candidate import DesignProblem, GraspSettings, quantise
        from gripcad.templates import load_template  # noqa: F401
    except ImportError as exc:
        return {"available": False, "missing": str(exc)}
    grasps = 30 if quick else 200
    n_cand = 4 if quick else 12
    objs = tuple(load_object(n, egad_dir=egad_dir) for n in ("E1", "F1"))
    prob = DesignProblem(template_name="robotiq_like", mode="symmetric", objects=objs,
                         grasp=GraspSettings(n_grasps=grasps, top_k=5))
    rng = np.random.default_rng(0)
    b = np.asarray(prob.bounds)
    xs = [prob.baseline_vector()] + [rng.uniform(b[:, 0], b[:, 1]) for _ in range(n_cand - 1)]
    xs = [quantise(x, prob.quanta, prob.bounds) for x in xs]
    # warm-up on a feasible candidate: imports, numba JIT of the closing kernels, object SDFs (one-off per worker)
    t_warm = time.perf_counter()
    for x in xs:
        if prob.evaluate(x).feasible:
            break
    t_warm = time.perf_counter() - t_warm
    results, walls = [], []
    for x in xs:
        t0 = time.perf_counter()
        results.append(prob.evaluate(x))
        walls.append(time.perf_counter() - t0)
    tot = {k: float(sum(getattr(r.timings, k) for r in results)) for k in ("build_s", "checks_s", "closing_s",
                                                                             "metric_s")}
    wall = float(sum(walls))
    per = {k: v / len(xs) for k, v in tot.items()}
    per["overhead_s"] = max(0.0, wall / len(xs) - sum(per.values()))
    feas = [r for r in results if r.feasible]
    # extrapolate to 500 grasps: the grasp stages scale with the number of grasps, CAD and checks do not
    scale = PAPER_GRASPS / grasps
    per_500 = (per["build_s"] + per["checks_s"] + per["overhead_s"]
               + (per["closing_s"] + per["metric_s"]) * scale)
    # a feasible candidate is the expensive kind (grasps are skipped for infeasible ones); DE's population
    # turns mostly feasible, so the all-feasible figure is the honest upper bound
    if feas:
        f_grasp = sum(r.timings.closing_s + r.timings.metric_s for r in feas) / len(feas)
        f_cad = sum(r.timings.build_s + r.timings.checks_s for r in feas) / len(feas)
        feasible_500 = f_cad + f_grasp * scale
    else:
        feasible_500 = float("nan")
    return {"available": True, "grasps": grasps, "candidates": len(xs), "feasible": len(feas),
            "per_candidate_s": per, "wall_per_candidate_s": wall / len(xs), "evals_per_s_serial": len(xs) / wall,
            "per_candidate_500_grasps_s": per_500, "per_feasible_candidate_500_grasps_s": feasible_500,
            "baseline_objective": results[0].objective, "warmup_s": t_warm,
            "reasons": sorted({r.reason.value for r in results})}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (< 1 min)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--egad-dir", default=os.environ.get("GRIPCAD_EGAD_DIR"))
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    ex = bench_pool_and_dask(a.workers, a.quick)
    print(f"pool: serial generation of {PAPER_POP} busy candidates {ex['serial_generation_s']:.3f} s, "
          f"{a.workers} workers {ex['pool_generation_s']:.3f} s -> speedup {ex['pool_speedup']:.2f}x, "
          f"efficiency {100 * ex['pool_efficiency']:.1f} %")
    if "dask_overhead_per_generation_s" in ex:
        print(f"dask: {1e3 * ex['dask_overhead_per_generation_s']:.1f} ms extra per generation of {PAPER_POP} "
              f"near-free tasks vs the pool; busy generation {ex['dask_generation_busy_s']:.3f} s "
              f"(efficiency {100 * ex['dask_efficiency']:.1f} %)")
    if "pool_generation_free_s" in ex:
        print(f"pool: {1e3 * ex['pool_generation_free_s']:.1f} ms per generation of {PAPER_POP} near-free tasks "
              f"(its own overhead; wall efficiency above also depends on the other load on this shared machine)")
    pipe = bench_pipeline(a.quick, a.egad_dir)
    head = {"pool_efficiency_2w": round(ex["pool_efficiency"], 3), "pool_speedup": round(ex["pool_speedup"], 3),
            "dask_overhead_per_generation_s": round(ex.get("dask_overhead_per_generation_s", float("nan")), 4),
            "pipeline_available": pipe["available"]}
    if pipe["available"]:
        per = pipe["per_candidate_s"]
        print(f"pipeline ({pipe['grasps']} grasps, E1+F1, {pipe['candidates']} candidates, "
              f"{pipe['feasible']} feasible): {pipe['wall_per_candidate_s']:.3f} s/candidate serial = "
              + ", ".join(f"{k[:-2]} {v:.3f}" for k, v in per.items()) + f" (one-off warm-up {pipe['warmup_s']:.1f} s)")
        n_evals = PAPER_POP * (PAPER_GENERATIONS + 1)
        paper_s = n_evals * pipe["per_candidate_500_grasps_s"] / (a.workers * ex["pool_efficiency"])
        print(f"paper scale: {n_evals} evaluations x {pipe['per_candidate_500_grasps_s']:.3f} s / "
              f"({a.workers} workers x {100 * ex['pool_efficiency']:.0f} %) = {paper_s / 60:.1f} min "
              f"(target {TARGET_S / 60:.0f} min; ratio {paper_s / TARGET_S:.2f}; no cache hits assumed)")
        if pipe["per_feasible_candidate_500_grasps_s"] == pipe["per_feasible_candidate_500_grasps_s"]:
            up = n_evals * pipe["per_feasible_candidate_500_grasps_s"] / (a.workers * ex["pool_efficiency"])
            print(f"paper scale if every candidate were feasible: {pipe['per_feasible_candidate_500_grasps_s']:.3f} s "
                  f"each -> {up / 60:.1f} min (ratio {up / TARGET_S:.2f}); the target needs <= "
                  f"{TARGET_S * a.workers / n_evals:.3f} s per candidate on {a.workers} workers")
            head["paper_scale_all_feasible_min"] = round(up / 60, 2)
        if "pool_generation_free_s" in ex:  # load-independent bound from the pool's own per-generation overhead
            work = PAPER_POP * pipe["per_candidate_500_grasps_s"] / a.workers
            head["pool_efficiency_bound_real"] = round(work / (work + ex["pool_generation_free_s"]), 4)
            print(f"pool overhead vs a real generation ({work:.1f} s of work per worker): efficiency bound "
                  f"{100 * head['pool_efficiency_bound_real']:.2f} % on idle cores")
        head.update({"evals_per_s_2w": round(a.workers * ex["pool_efficiency"] / pipe["per_candidate_500_grasps_s"],
                                             3),
                     "paper_scale_min": round(paper_s / 60, 2), "paper_target_ratio": round(paper_s / TARGET_S, 3),
                     "per_candidate_s": {k: round(v, 4) for k, v in per.items()}})
    else:
        print(f"pipeline: not measured ({pipe['missing']})")
    head["bench_s"] = round(time.perf_counter() - t0, 1)
    head["load_avg_1min"] = round(os.getloadavg()[0], 2)  # the machine is shared: efficiency needs idle cores
    print(f"load average during the bench: {head['load_avg_1min']} on {os.cpu_count()} cores")
    print(json.dumps(head, allow_nan=False if all(v == v for v in head.values() if isinstance(v, float)) else True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
