"""Benchmark grasp closing + contacts + metric against a paper-style reference closer, in the same run.

Reference closer (written here, as the issue asks): the same design, object meshes and sample poses; each finger
steps its angle by 1 degree and runs one python-fcl ``collide`` per link per step against the object's BVH (all
BVHs built once and kept alive); the first colliding link decides pinch / encompassing / blocked exactly as in
``gripcad.grasp.closing``. Its contacts are fcl's contact positions at the final state, with inward normals taken
from the object's closest triangle (trimesh), thinned to 4 per link, scored with the same metric.

Reported: agreement (final joint angles within 1 deg, valid/invalid verdict, Q), grasps/s for closing+contacts
and with the gravity metric, the ratio against the reference, scaling with the number of grasps and with the
object's triangle count (E1 vs its 4x subdivision), and peak RSS. Timings take the minimum of repeats (the
machine is shared). Last stdout line: one JSON object with the headline figures.

    .venv/bin/python scripts/bench_grasps.py --quick      # < 1 min
    .venv/bin/python scripts/bench_grasps.py              # 500 grasps per object
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import time
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class _Obj:
    name: str
    mesh: object
    key: str
    mass_kg: float = 0.25


def _fcl_model(vertices, faces):
    import fcl

    m = fcl.BVHModel()
    m.beginModel(len(vertices), len(faces))
    m.addSubModel(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int32))
    m.endModel()
    return m


class ReferenceCloser:
    """Paper-style closer: 1-degree steps, one fcl collide per link per step, BVHs kept alive."""

    def __init__(self, kin, part_meshes, obj, step_rad=0.017453292519943295):  # 1 deg
        import fcl

        self.fcl = fcl
        self.kin = kin
        self.step = step_rad
        self.q_max = float(kin.q_limits_rad[1])
        self.curl = float(kin.curl_limit_rad)
        self.obj_mesh = obj.mesh
        self.obj = fcl.CollisionObject(_fcl_model(obj.mesh.vertices, obj.mesh.faces), fcl.Transform())
        models = {name: _fcl_model(pm.vertices, pm.faces) for name, pm in part_meshes.items()}
        self.links = {}
        for f in kin.fingers:
            self.links[f] = [(i.name, kin.link_roles.get(i.link, "ground"), fcl.CollisionObject(models[i.part]))
                             for i in kin.instances if i.finger == f and i.part in models
                             and kin.link_roles.get(i.link, "ground") != "ground"]
        n1 = int(math.floor(self.q_max / self.step + 1e-9))
        self.q1 = np.arange(n1 + 1) * self.step
        self.t1 = {f: kin.finger_poses(f, self.q1, self.q1) for f in kin.fingers}
        self.req = fcl.CollisionRequest()
        self.req_c = fcl.CollisionRequest(num_max_contacts=200, enable_contact=True)

    def _hits(self, finger, poses, idx, pose, skip_proximal=False):
        roles = set()
        for name, role, co in self.links[finger]:
            if skip_proximal and role == "proximal":
                continue
            t = pose @ poses[name][idx]
            if not np.all(np.isfinite(t)):
                return None
            co.setTransform(self.fcl.Transform(t[:3, :3], t[:3, 3]))
            res = self.fcl.CollisionResult()
            if self.fcl.collide(co, self.obj, self.req, res):
                roles.add(role)
        return roles

    def close_one(self, pose):
        """Per finger: (mode, q_spring, q_driver) for one gripper->object pose (4, 4)."""
        out = []
        for f in self.kin.fingers:
            mode, qs, qd = "missed", self.q1[-1], self.q1[-1]
            for j in range(len(self.q1)):
                roles = self._hits(f, self.t1[f], j, pose)
                if roles is None:
                    qs = qd = self.q1[max(j - 1, 0)]
                    break
                if roles:
                    qs = qd = self.q1[j]
                    if "drive" in roles:
                        mode = "blocked"
                    elif "distal" in roles:
                        mode = "pinch"
                    else:
                        mode = "encompassing"
                        qdd = np.arange(1, int(math.floor(min(self.curl, self.q_max - qs) / self.step + 1e-9)) + 1)
                        qd_list = qs + qdd * self.step
                        if len(qd_list):
                            t2 = self.kin.finger_poses(f, qd_list, np.full(len(qd_list), qs))
                            for k in range(len(qd_list)):
                                r2 = self._hits(f, t2, k, pose, skip_proximal=True)
                                if r2 is None:
                                    break
                                qd = qd_list[k]
                                if r2:
                                    break
                    break
            out.append((mode, qs, qd))
        return out

    def contacts(self, pose, state, max_per_link=4):
        """fcl contact positions at the final state + inward normals of the object's closest triangles."""
        import trimesh

        pts, links = [], []
        for fi, f in enumerate(self.kin.fingers):
            _, qs, qd = state[fi]
            poses = self.kin.finger_poses(f, np.array([qd]), np.array([qs]))
            for name, _role, co in self.links[f]:
                t = pose @ poses[name][0]
                if not np.all(np.isfinite(t)):
                    continue
                co.setTransform(self.fcl.Transform(t[:3, :3], t[:3, 3]))
                res = self.fcl.CollisionResult()
                if self.fcl.collide(co, self.obj, self.req_c, res):
                    p = np.array([c.pos for c in res.contacts])
                    keep = [0]
                    for _ in range(min(max_per_link, len(p)) - 1):
                        d = np.min(np.linalg.norm(p[:, None] - p[keep][None], axis=2), axis=1)
                        if d.max() < 1.0:
                            break
                        keep.append(int(np.argmax(d)))
                    pts.append(p[keep])
                    links += [name] * len(keep)
        if not pts:
            return np.zeros((0, 3)), np.zeros((0, 3)), []
        p = np.vstack(pts)
        closest, _, tri = trimesh.proximity.closest_point(self.obj_mesh, p)
        return closest, -self.obj_mesh.face_normals[tri], links


def _time(fn, repeats):
    best = math.inf
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer grasps (< 1 min)")
    ap.add_argument("--egad-dir", default=os.environ.get("GRIPCAD_EGAD_DIR"))
    args = ap.parse_args(argv)

    from gripcad.cad import mesh_parts
    from gripcad.grasp import closing, contacts, metrics, quality, sdf
    from gripcad.grasp.config import GraspConfig
    from gripcad.objects import load_object
    from gripcad.templates import load_template

    n = 100 if args.quick else 500
    n_ref = 40 if args.quick else n  # the full run compares every grasp
    repeats = 3
    tpl = load_template("robotiq_like")
    params = tpl.PRESETS["baseline"]
    kin = tpl.kinematics(params)
    meshes = mesh_parts(tpl.build(params), "optimiser")
    cfg = GraspConfig(n_grasps=n)
    head: dict = {"n_grasps": n, "n_reference": n_ref}
    t_model, model = _time(lambda: closing.build_model(kin, meshes, cfg), 2)
    print(f"design model (pose tables, probes): {t_model * 1e3:.0f} ms per design")
    head["model_ms"] = round(t_model * 1e3, 1)
    agree_q, agree_r, agree_v, q_rel = [], [], [], []
    rates, rates_m, rates_ref = [], [], []
    for name in ("E1", "F1"):
        obj = load_object(name, egad_dir=args.egad_dir)
        t_sdf, grid = _time(lambda o=obj: sdf.object_sdf(o, disk_cache=False), 1)  # time a real build
        closed = quality.close_object(model, obj, cfg)  # also warms the numba caches
        poses = closed.poses

        def close_contacts(poses=poses, grid=grid):
            r = closing.close(model, grid, poses, cfg.contact_tol_mm, cfg.min_step_grid)
            contacts.collect(model, grid, poses, r, tol_mm=cfg.patch_tol_mm, max_per_link=cfg.max_points_per_link)
            return r

        t_cc, res = _time(close_contacts, repeats)
        t_metric, (scores, n_lp) = _time(lambda c=closed, o=obj: quality.score_grasps(c, o, cfg), repeats)
        t_select, _ = _time(lambda o=obj: quality.close_object(model, o, cfg), repeats)
        rate = len(poses) / t_cc
        rate_m = len(poses) / (t_cc + t_metric)
        # reference on the first n_ref samples
        ref = ReferenceCloser(kin, meshes, obj)
        t0 = time.perf_counter()
        ref_states = [ref.close_one(poses[s]) for s in range(n_ref)]
        t_ref = time.perf_counter() - t0
        rate_ref = n_ref / t_ref
        ours_qd = np.degrees(res.q_driver_rad[:n_ref])
        ours_qs = np.degrees(res.q_spring_rad[:n_ref])
        ref_qd = np.degrees(np.array([[st[2] for st in s] for s in ref_states]))
        ref_qs = np.degrees(np.array([[st[1] for st in s] for s in ref_states]))
        top = math.degrees(ref.q1[-1])  # the reference's 1-deg grid ends below q_max: compare there
        ours_qd, ours_qs = np.minimum(ours_qd, top), np.minimum(ours_qs, top)
        # Both closers report the first state in contact on their own grid (ours 0.25 deg, the reference 1 deg,
        # which overshoots the true contact by [0, 1) deg), so with exact detection |ours - ref| < 1 deg.
        # A grasp agrees when q_spring and q_driver of both fingers are within 1 deg of the reference's.
        ok_angle = np.all((np.abs(ours_qd - ref_qd) <= 1.0) & (np.abs(ours_qs - ref_qs) <= 1.0), axis=1)
        ours_m = np.array([[closing.FINGER_MODES[m] for m in row] for row in res.finger_mode[:n_ref]])
        ok_mode = np.all(ours_m == np.array([[st[0] for st in s] for s in ref_states]), axis=1)
        ours_valid = closed.mode[:n_ref] < 2
        ref_valid = np.array([all(st[0] in ("pinch", "encompassing") for st in s) for s in ref_states])
        # Q of the reference: its own contacts, same metric, same top-k rule (over the same n_ref samples)
        ref_scores = np.full(n_ref, math.inf)
        for s in np.flatnonzero(ref_valid):
            p, nr, _ = ref.contacts(poses[s], ref_states[s])
            ref_scores[s] = metrics.gravity_resistance(p, nr, np.zeros(3), mu=cfg.mu, gamma_mm=cfg.gamma_mm,
                                                       n_edges=cfg.n_edges)
        ours_sub = np.full(n_ref, math.inf)
        for s in np.flatnonzero(ours_valid):
            p, nr, _ = closed.contacts.of(int(s))
            ours_sub[s] = metrics.gravity_resistance(p, nr, np.zeros(3), mu=cfg.mu, gamma_mm=cfg.gamma_mm,
                                                     n_edges=cfg.n_edges)
        k = cfg.top_k
        q_ours = float(np.mean(np.sort(ours_sub)[:k]))
        q_ref = float(np.mean(np.sort(ref_scores)[:k]))
        rel = abs(q_ours - q_ref) / q_ref if math.isfinite(q_ref) else math.nan
        agree_q.append(float(ok_angle.mean()))
        agree_r.append(float(ok_mode.mean()))
        agree_v.append(float(np.mean(ours_valid == ref_valid)))
        q_rel.append(rel)
        rates.append(rate)
        rates_m.append(rate_m)
        rates_ref.append(rate_ref)
        print(f"{name}: {len(poses)} grasps; SDF build {t_sdf:.2f} s (once per object); closing+contacts "
              f"{rate:,.0f} grasps/s, with gravity metric {rate_m:,.0f} grasps/s ({n_lp} LPs, numba simplex); "
              f"sampling+closing+contacts end to end {len(poses) / t_select:,.0f} grasps/s")
        print(f"{name}: reference (1 deg, fcl per link per step) {rate_ref:,.1f} grasps/s -> ours/ref "
              f"{rate / rate_ref:,.1f}x")
        print(f"{name}: agreement on {n_ref} grasps: angles within 1 deg {100 * ok_angle.mean():.1f} % (finger "
              f"modes {100 * ok_mode.mean():.1f} %), valid verdict "
              f"{100 * np.mean(ours_valid == ref_valid):.1f} %, top-{k} Q ours {q_ours:.3f} N vs ref {q_ref:.3f} N "
              f"({100 * rel:.1f} %)")
        head[name] = {"grasps_per_s": round(rate), "grasps_per_s_with_metric": round(rate_m),
                      "reference_grasps_per_s": round(rate_ref, 2), "ratio_vs_reference": round(rate / rate_ref, 1),
                      "angles_within_1deg": round(float(ok_angle.mean()), 4),
                      "modes_equal": round(float(ok_mode.mean()), 4),
                      "verdict_agreement": round(float(np.mean(ours_valid == ref_valid)), 4),
                      "q_ours": round(q_ours, 4), "q_ref": round(q_ref, 4), "q_rel_diff": round(rel, 4),
                      "sdf_build_s": round(t_sdf, 2)}
    rss_eval_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # before the 4x-subdivided SDF
    # scaling with the number of grasps (E1)
    obj = load_object("E1", egad_dir=args.egad_dir)
    grid = sdf.object_sdf(obj, disk_cache=False)
    big = quality.close_object(model, obj, GraspConfig(n_grasps=2 * n))
    scal = {}
    for m in (n // 4, n // 2, n, 2 * n):
        p = big.poses[:m]
        t, _ = _time(lambda p=p: closing.close(model, grid, p, cfg.contact_tol_mm, cfg.min_step_grid), repeats)
        scal[m] = t
    print("scaling with grasps (E1 closing): " + ", ".join(f"{m}: {1e3 * t:.1f} ms ({m / t:,.0f}/s)"
                                                              for m, t in scal.items()))
    head["scaling_grasps_ms"] = {str(m): round(1e3 * t, 2) for m, t in scal.items()}
    # scaling with the triangle count: E1 vs its 4x subdivision (same surface, 4x triangles)
    fine = obj.mesh.subdivide()
    fobj = _Obj("E1x4", fine, obj.key + ":subdiv")
    t_fine_sdf, fgrid = _time(lambda: sdf.object_sdf(fobj, disk_cache=False), 1)
    p = big.poses[:n]
    t_c, _ = _time(lambda: closing.close(model, grid, p, cfg.contact_tol_mm, cfg.min_step_grid), repeats)
    t_f, _ = _time(lambda: closing.close(model, fgrid, p, cfg.contact_tol_mm, cfg.min_step_grid), repeats)
    ref_c = ReferenceCloser(kin, meshes, obj)
    ref_f = ReferenceCloser(kin, meshes, fobj)
    m_ref = max(5, n_ref // 4)
    tr_c, _ = _time(lambda: [ref_c.close_one(p[s]) for s in range(m_ref)], 1)
    tr_f, _ = _time(lambda: [ref_f.close_one(p[s]) for s in range(m_ref)], 1)
    print(f"triangles {len(obj.mesh.faces)} -> {len(fine.faces)}: ours closing {1e3 * t_c:.1f} -> {1e3 * t_f:.1f} ms "
          f"(x{t_f / t_c:.2f}; SDF build {t_fine_sdf:.1f} s once), reference x{tr_f / tr_c:.2f}")
    head["triangle_scaling"] = {"faces": [len(obj.mesh.faces), len(fine.faces)], "ours_ratio": round(t_f / t_c, 2),
                                "reference_ratio": round(tr_f / tr_c, 2)}
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"peak RSS {rss_eval_mb:.0f} MiB for the evaluation of E1 + F1 (+ reference closers); {rss_mb:.0f} MiB "
          "after building the SDF of the 4x-subdivided E1 (52k triangles) for the scaling figure")
    head.update({"grasps_per_s": round(min(rates)), "grasps_per_s_with_metric": round(min(rates_m)),
                 "ratio_vs_reference": round(min(r / q for r, q in zip(rates, rates_ref, strict=True)), 1),
                 "angles_within_1deg": round(min(agree_q), 4),
                 "modes_equal": round(min(agree_r), 4), "verdict_agreement": round(min(agree_v), 4),
                 "q_rel_diff_max": round(max(q_rel), 4), "peak_rss_mib": round(rss_mb),
                 "peak_rss_eval_mib": round(rss_eval_mb)})
    sys.stdout.write(json.dumps(head) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
