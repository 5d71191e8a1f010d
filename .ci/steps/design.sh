#!/usr/bin/env bash
# The issue-6 demo end to end: `gripcad design --objects E1 F1 --quick` (about a minute on 2 cores) into a temp
# dir, then check that the run folder holds every promised output and print Table I. Exit 0 = feasible winner;
# exit 3 = the run completed but its winner fails a check at print fidelity: reported loudly, not hidden, and
# it does not stop CI (the outputs are still all required). Any other exit code fails the step.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
set +e
.venv/bin/gripcad design --objects E1 F1 --quick --out "$out" --run-name ci
rc=$?
set -e
if [ "$rc" -ne 0 ] && [ "$rc" -ne 3 ]; then
  echo "FATAL: gripcad design --quick exited $rc" >&2
  exit 1
fi
run="$out/stl/ci"
for f in best_params.toml checkpoint.json history.jsonl constraints.json constraints.html evaluation.json \
         convergence.png run.json; do
  [ -s "$run/$f" ] || { echo "FATAL: $run/$f missing or empty" >&2; exit 1; }
done
ls "$run"/print/*.stl >/dev/null 2>&1 || ls "$run"/*.stl >/dev/null 2>&1 || { echo "FATAL: no part STLs" >&2; exit 1; }
.venv/bin/python - "$run" <<'PY'
import json, sys
run = sys.argv[1]
t = json.load(open(f"{run}/evaluation.json"))
for col, c in t["columns"].items():
    print(f"{col:20s} feasible={c.get('feasible')} best={c.get('best')} top_k={c.get('top_k')}")
print("optimised at least as good as baseline (measured):", t["optimised_objective_at_least_baseline"], t["comparison"])
r = json.load(open(f"{run}/run.json"))
print("winner feasible at print fidelity:", r["winner_feasible_on_export"], r["winner_export_reason"])
PY
[ "$rc" -eq 0 ] || echo "WARNING: design --quick found no winner that passes every check at print fidelity (exit 3)"
