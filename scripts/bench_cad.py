"""Benchmark: build + tessellate one robotiq_like candidate (all parts) at optimiser fidelity.

Candidates are seeded random symmetric design vectors that pass the kinematics (what the optimiser builds
per evaluation). Reference measured in the same run: the same candidates at print fidelity (real gear teeth,
fine mesh). Prints per-stage medians and ratios; the last stdout line is ONE JSON object of headline figures.

    python scripts/bench_cad.py --quick      # < 1 min
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numpy as np


def _candidates(tpl, n: int, seed: int):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(tpl.design_bounds("symmetric")).T
    out = []
    while len(out) < n:
        p = tpl.params_from_vector(rng.uniform(lo, hi), "symmetric")
        if tpl.kinematics(p).ok:
            out.append(p)
    return out


def _run(tpl, params, fidelity):
    from gripcad.cad import mesh_parts

    build_ms, tess_ms, total_ms, cpu_ms, tris = [], [], [], [], []
    for p in params:
        c0 = time.process_time()
        t0 = time.perf_counter()
        res = tpl.build(p, fidelity=fidelity)
        t1 = time.perf_counter()
        if not res.ok:
            raise SystemExit(f"candidate failed to build: {res.reason.value}: {res.message}")
        meshes = mesh_parts(res, fidelity)
        t2 = time.perf_counter()
        cpu_ms.append((time.process_time() - c0) * 1e3)
        build_ms.append((t1 - t0) * 1e3)
        tess_ms.append((t2 - t1) * 1e3)
        total_ms.append((t2 - t0) * 1e3)
        tris.append(sum(len(m.faces) for m in meshes.values()))
    return build_ms, tess_ms, total_ms, cpu_ms, tris


def _load() -> float:
    try:
        import os

        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer candidates (< 1 min)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    n_opt, n_print = (25, 4) if args.quick else (120, 12)

    t = time.perf_counter()
    import cadquery  # noqa: F401  (the one-off import is not part of a candidate's cost)
    import_s = time.perf_counter() - t
    from gripcad.templates import load_template

    tpl = load_template("robotiq_like")
    base = tpl.PRESETS["baseline"]
    t = time.perf_counter()
    _run(tpl, [base], "optimiser")  # cold: fills the per-process caches of fixed-param solids
    cold_ms = (time.perf_counter() - t) * 1e3

    cands = _candidates(tpl, n_opt, args.seed)
    b, s, tot, cpu, tris = _run(tpl, cands, "optimiser")
    pb, ps, ptot, pcpu, ptris = _run(tpl, cands[:n_print], "print")
    med = statistics.median(tot)
    pmed = statistics.median(ptot)
    print(f"cadquery import: {import_s:.2f} s (once per process); cold first build+tessellate: {cold_ms:.0f} ms",
          file=sys.stderr)
    print(f"optimiser fidelity, {len(tot)} random candidates: build {statistics.median(b):.1f} ms + tessellate "
          f"{statistics.median(s):.1f} ms = {med:.1f} ms median (p90 {np.percentile(tot, 90):.1f} ms), "
          f"{int(statistics.median(tris))} triangles")
    print(f"  CPU time of this process per candidate: {statistics.median(cpu):.1f} ms median (wall time above "
          f"includes waiting for the shared cores; load average {_load():.1f})")
    print(f"print fidelity (reference), {len(ptot)} candidates: {pmed:.1f} ms median, "
          f"{int(statistics.median(ptris))} triangles")
    print(f"ratio print / optimiser: {pmed / med:.2f}x")
    print(json.dumps({"optimiser_median_ms": round(med, 2), "optimiser_p90_ms": round(float(np.percentile(tot, 90)), 2),
                      "build_median_ms": round(statistics.median(b), 2),
                      "tessellate_median_ms": round(statistics.median(s), 2),
                      "print_median_ms": round(pmed, 2), "ratio_print_over_optimiser": round(pmed / med, 3),
                      "optimiser_cpu_median_ms": round(statistics.median(cpu), 2),
                      "print_cpu_median_ms": round(statistics.median(pcpu), 2), "load_average": round(_load(), 2),
                      "target_ms": 100.0, "meets_target": bool(med <= 100.0), "n": len(tot),
                      "triangles_median": int(statistics.median(tris)), "cold_ms": round(cold_ms, 1)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
