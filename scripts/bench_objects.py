"""Benchmark of the object library: cold ``load_object`` per EGAD object, and the cached second call.

Reference measured in the same run: a bare ``trimesh.load(process=False)`` of the same file (parse only).
The ratio (prepare time / bare parse time) says what validation, solid facts, OBB scaling and centring
cost on top of reading the file.

Usage: ``python scripts/bench_objects.py [--quick] [--egad-dir DIR]`` (default: $GRIPCAD_EGAD_DIR or the cache).
``--quick`` loads E1, F1 and A3; the full run loads all 49. The last stdout line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="E1, F1, A3 only (< 10 s)")
    ap.add_argument("--egad-dir", default=None)
    args = ap.parse_args(argv)

    import trimesh

    from gripcad.objects import load_object, registry
    from gripcad.objects.load import _prepare
    from gripcad.objects.resolve import egad_path

    names = ("E1", "F1", "A3") if args.quick else registry.NAMES
    rows = []
    for name in names:
        path = egad_path(name, args.egad_dir, download=False)
        t0 = time.perf_counter()
        trimesh.load(str(path), file_type="obj", process=False, force="mesh")
        t_ref = time.perf_counter() - t0
        _prepare.cache_clear()
        t0 = time.perf_counter()
        obj = load_object(name, egad_dir=args.egad_dir, download=False)
        t_cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        load_object(name, egad_dir=args.egad_dir, download=False)
        t_hot = time.perf_counter() - t0
        rows.append((name, obj.n_faces, t_ref, t_cold, t_hot))
        print(f"{name}: {obj.n_faces:6d} faces  parse {t_ref * 1e3:7.1f} ms  load_object {t_cold * 1e3:7.1f} ms "
              f"(x{t_cold / t_ref:5.2f} of parse)  cached {t_hot * 1e6:7.1f} us", file=sys.stderr)
    ratios = sorted(r[3] / r[2] for r in rows)
    e1 = next((r for r in rows if r[0] == "E1"), rows[0])
    print(json.dumps({
        "objects": len(rows),
        "e1_load_ms": round(e1[3] * 1e3, 1),
        "e1_parse_ms": round(e1[2] * 1e3, 1),
        "median_load_over_parse": round(ratios[len(ratios) // 2], 2),
        "max_load_ms": round(max(r[3] for r in rows) * 1e3, 1),
        "total_load_s": round(sum(r[3] for r in rows), 3),
        "cached_call_us_max": round(max(r[4] for r in rows) * 1e6, 1),
    }))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
