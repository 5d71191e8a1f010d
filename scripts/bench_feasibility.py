"""Benchmark: all feasibility checks of one candidate at optimiser fidelity, and how the time splits.

Candidates are the robotiq_like baseline and seeded random design vectors around it (what DE evaluates).
Build + tessellation (the template's and cad's cost) is timed apart from the checks (this module's cost).
Same-run references for the interference engine, per pair-pose tested:
  * naive fcl: a fresh BVH per instance per pose (what trimesh's single-shot CollisionManager calls do);
  * manifold-only: a manifold3d intersection for every pair at every pose (no broad phase, no fcl).
The last stdout line is ONE JSON object of headline figures.

    .venv/bin/python scripts/bench_feasibility.py --quick
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numpy as np


def _candidates(tpl, n: int, seed: int):
    base = tpl.PRESETS["baseline"]
    out = [base]
    rng = np.random.default_rng(seed)
    x0 = np.asarray(tpl.design_vector(base, "symmetric"), dtype=np.float64)
    bounds = np.asarray(tpl.design_bounds("symmetric"), dtype=np.float64)
    while len(out) < n:
        x = np.clip(x0 * rng.uniform(0.85, 1.15, x0.size), bounds[:, 0], bounds[:, 1])
        out.append(tpl.params_from_vector(x, "symmetric", base))
    return out


def _naive_reference(ev, n_poses: int):
    """Seconds per pair-pose for (naive fcl with a BVH rebuilt per pose, manifold-only) on the baseline."""
    import fcl

    from gripcad.feasibility.evaluate import _pairs
    from gripcad.feasibility.interference import part_geometry

    kin, par = ev.kinematics, ev.parallel
    inst = ev.instances
    pairs, _ = _pairs(inst, kin.joints, "pad", cross_finger=True)
    ks = np.unique(np.linspace(0, par.q_driver_rad.size - 1, n_poses).astype(int))
    geo = {n: part_geometry(m.vertices, m.faces) for n, m in ev.meshes.items()}
    t = time.perf_counter()
    n = 0
    for k in ks:
        objs = []
        for r, ins in enumerate(inst):
            m = ev.meshes[ins.part]
            bvh = fcl.BVHModel()
            bvh.beginModel(len(m.vertices), len(m.faces))
            bvh.addSubModel(m.vertices, m.faces.astype(np.int32))
            bvh.endModel()
            T = par.poses[r, k]
            objs.append(fcl.CollisionObject(bvh, fcl.Transform(T[:3, :3], T[:3, 3])))
        for p in pairs:
            fcl.collide(objs[p.a], objs[p.b], fcl.CollisionRequest(), fcl.CollisionResult())
            n += 1
    naive = (time.perf_counter() - t) / max(n, 1)
    t = time.perf_counter()
    n = 0
    for k in ks[: max(2, len(ks) // 3)]:
        for p in pairs:
            Ta, Tb = par.poses[p.a, k], par.poses[p.b, k]
            a = geo[inst[p.a].part].manifold.transform(np.ascontiguousarray(Ta[:3, :4]))
            b = geo[inst[p.b].part].manifold.transform(np.ascontiguousarray(Tb[:3, :4]))
            (a ^ b).volume()
            n += 1
    man = (time.perf_counter() - t) / max(n, 1)
    return naive, man, len(pairs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="< 1 min: fewer candidates and reference poses")
    ap.add_argument("--candidates", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    n_cand = args.candidates or (4 if args.quick else 12)

    from gripcad.cad import mesh_parts
    from gripcad.feasibility import evaluate_full
    from gripcad.templates import load_template

    tpl = load_template("robotiq_like")
    cands = _candidates(tpl, n_cand, args.seed)
    # warm-up: imports, numba/embree/fcl first calls, the template's fixed-part cache
    b0 = tpl.build(cands[0])
    m0 = mesh_parts(b0)
    ev0 = evaluate_full(tpl, cands[0], build=b0, meshes=m0, full=True)

    build_s, check_s, check_cpu, stages, feasible = [], [], [], {}, 0
    for p in cands:
        t = time.perf_counter()
        b = tpl.build(p)
        if not b.ok:
            continue
        m = mesh_parts(b)
        build_s.append(time.perf_counter() - t)
        t, c = time.perf_counter(), time.process_time()
        ev = evaluate_full(tpl, p, build=b, meshes=m, full=True)
        check_s.append(time.perf_counter() - t)
        check_cpu.append(time.process_time() - c)
        feasible += ev.report.feasible
        for k, v in ev.report.timings_s:
            stages.setdefault(k, []).append(v)
        print(f"candidate {len(check_s)}: checks {check_s[-1] * 1e3:7.1f} ms, build+mesh {build_s[-1] * 1e3:7.1f} ms, "
              f"feasible={ev.report.feasible} ({ev.report.reason.value}), poses {ev.report.n_poses}",
              file=sys.stderr)
    # repeat the baseline with everything cached (unchanged parts between candidates are the common case)
    t = time.perf_counter()
    ev_w = evaluate_full(tpl, cands[0], build=b0, meshes=m0, full=True)
    warm_baseline = time.perf_counter() - t

    med = statistics.median(check_s)
    split = {k: statistics.median(v) for k, v in stages.items()}
    tot = sum(split.values()) or 1.0
    print("\ntime split of the checks (median over candidates):")
    for k, v in split.items():
        print(f"  {k:28s} {v * 1e3:8.1f} ms  {100 * v / tot:5.1f} %")

    naive, man, n_pairs = _naive_reference(ev0, 6 if args.quick else 20)
    # the engine's cost per pair-pose over the baseline's sampled states (both modes), warm (the first call
    # also pays numba's kernel load and the BVH builds)
    eng = (dict(ev_w.report.timings_s)["interference_parallel"] + dict(ev_w.report.timings_s)[
        "interference_encompassing"])
    pp = n_pairs * (ev_w.report.n_poses["parallel"] + ev_w.report.n_poses["encompassing"])
    eng_pp = eng / pp
    print(f"\ninterference per pair-pose: engine {eng_pp * 1e6:.2f} us, naive fcl (BVH per pose) "
          f"{naive * 1e6:.1f} us ({naive / eng_pp:.0f}x), manifold-only {man * 1e6:.1f} us ({man / eng_pp:.0f}x)")
    cpu = statistics.median(check_cpu)
    print(f"checks per candidate: median {med * 1e3:.1f} ms wall, {cpu * 1e3:.1f} ms CPU (the machine is shared; "
          f"CPU time is the less load-dependent figure) (target <= 100 ms); baseline fully cached "
          f"{warm_baseline * 1e3:.1f} ms; build+tessellate median {statistics.median(build_s) * 1e3:.1f} ms")
    print(json.dumps({
        "checks_median_ms": round(med * 1e3, 2), "checks_median_cpu_ms": round(cpu * 1e3, 2),
        "checks_cached_baseline_ms": round(warm_baseline * 1e3, 2),
        "build_mesh_median_ms": round(statistics.median(build_s) * 1e3, 2), "n_candidates": len(check_s),
        "n_feasible": int(feasible), "split_ms": {k: round(v * 1e3, 2) for k, v in split.items()},
        "engine_us_per_pair_pose": round(eng_pp * 1e6, 3), "naive_fcl_ratio": round(naive / eng_pp, 1),
        "manifold_only_ratio": round(man / eng_pp, 1), "meets_100ms": bool(med <= 0.1)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
