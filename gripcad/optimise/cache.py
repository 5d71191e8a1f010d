"""Quantised candidate cache: a repeated (quantised) candidate is never rebuilt.

Keys are integer grid indices ``round(xq / quanta)``, so two floats that quantise to the same print-resolution
design share one entry exactly. The driver holds the authoritative cache and merges what workers return;
each worker process also keeps its own (``worker_cache``) so a duplicate that reaches it is not re-evaluated.
"""

from __future__ import annotations

import json

import numpy as np

from gripcad.optimise.candidate import CandidateResult


def cache_key(xq, quanta) -> tuple[int, ...]:
    """The exact grid key of a quantised vector ``xq`` (n,) with steps ``quanta`` (n,)."""
    return tuple(int(k) for k in np.round(np.asarray(xq, dtype=np.float64) / np.asarray(quanta, dtype=np.float64)))


class CandidateCache:
    """Grid key -> :class:`CandidateResult`, with hit/miss counters."""

    def __init__(self, quanta):
        self.quanta = tuple(float(q) for q in quanta)
        self._store: dict[tuple[int, ...], CandidateResult] = {}
        self.hits = 0
        self.misses = 0

    def key(self, xq) -> tuple[int, ...]:
        return cache_key(xq, self.quanta)

    def get(self, xq) -> CandidateResult | None:
        r = self._store.get(self.key(xq))
        if r is None:
            self.misses += 1
        else:
            self.hits += 1
        return r

    def put(self, result: CandidateResult) -> None:
        self._store[self.key(result.x)] = result

    def merge(self, results) -> None:
        for r in results:
            self.put(r)

    def __contains__(self, xq) -> bool:
        return self.key(xq) in self._store

    def __len__(self) -> int:
        return len(self._store)

    def values(self):
        return self._store.values()


_WORKER_CACHES: dict[str, CandidateCache] = {}
#: Problems whose caches a worker keeps (a long-lived Dask worker may serve several runs).
MAX_WORKER_PROBLEMS = 4


def worker_cache(problem) -> CandidateCache:
    """This process's cache for ``problem``, keyed by its fingerprint (never by ``id()``, which is reused)."""
    key = json.dumps(problem.fingerprint(), sort_keys=True)
    c = _WORKER_CACHES.get(key)
    if c is None:
        while len(_WORKER_CACHES) >= MAX_WORKER_PROBLEMS:
            _WORKER_CACHES.pop(next(iter(_WORKER_CACHES)))
        c = _WORKER_CACHES[key] = CandidateCache(problem.quanta)
    return c


def evaluate_cached(problem, xq) -> CandidateResult:
    """Evaluate ``xq`` on ``problem`` through this process's cache."""
    c = worker_cache(problem)
    r = c.get(xq)
    if r is None:
        r = problem.evaluate(np.asarray(xq, dtype=np.float64))
        c.put(r)
    return r
