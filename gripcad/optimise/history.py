"""Per-evaluation history as JSON Lines: one line per newly evaluated candidate.

Each line: ``{"generation", "index", "params", "objective", "feasible", "penalty", "reason", "message",
"scores", "top_k", "timings"}`` (see :meth:`CandidateResult.to_json`); generation 0 is the initial population.
Lines are appended and fsynced once per generation; on resume, lines from a generation that had not been
checkpointed (lost in flight) are dropped so the file matches the checkpoint.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from gripcad import atomic

FILENAME = "history.jsonl"


class History:
    """Append-only JSONL writer for one run folder's history."""

    def __init__(self, path: str | Path, *, keep_until_generation: int | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if keep_until_generation is not None and self.path.exists():
            kept = [ln for ln in read(self.path) if ln["generation"] <= keep_until_generation]
            atomic.write_text(self.path, "".join(json.dumps(d, allow_nan=False) + "\n" for d in kept))
        elif keep_until_generation is None:
            atomic.write_text(self.path, "")
        self._fh = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - closed in close()
        self.n_written = 0

    def write(self, generation: int, results) -> None:
        """Append one line per result of ``generation`` and make them durable."""
        for i, r in enumerate(results):
            d = {"generation": int(generation), "index": i}
            d.update(r.to_json())
            self._fh.write(json.dumps(d, allow_nan=False) + "\n")
            self.n_written += 1
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        self._fh.close()


def read(path: str | Path) -> list[dict]:
    """All complete lines of a history file (a torn last line, from kill -9, is ignored)."""
    out = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            continue
    return out
