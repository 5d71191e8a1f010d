"""DE checkpoints: the complete solver state after a generation, written atomically as JSON.

scipy's ``DifferentialEvolutionSolver`` has no public state API, so the runner drives it one generation at a
time (``next(solver)``) and this module saves exactly what a generation reads and writes: the population
(unit-scaled), its energies, feasibility and constraint violation, ``_nfev``, the shuffled sample index
(``_select_samples`` permutes it in place, so its order is state) and the RNG state (numpy ``Generator``
bit-generator state or ``RandomState.get_state()``). Restoring these into a solver freshly built with the same
arguments continues bit-for-bit as if never stopped. Floats are written with ``repr`` (exact round trip).

A checkpoint also carries the run's fingerprint (problem + DE settings); :func:`check_matches` refuses
to resume a different command with one line saying what differs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gripcad import atomic
from gripcad.errors import UserError

FORMAT = "gripcad-de-checkpoint"
VERSION = 1
FILENAME = "checkpoint.json"


class CheckpointError(UserError):
    """A checkpoint is missing, corrupt or belongs to a different command."""


@dataclass(frozen=True)
class Checkpoint:
    """Solver state after ``generation`` completed generations (0 and ``population is None``: not started)."""

    fingerprint: dict
    generation: int
    converged: bool = False
    population: np.ndarray | None = None  # (np, n) float64 in [0, 1]
    population_energies: np.ndarray | None = None  # (np,) float64
    feasible: np.ndarray | None = None  # (np,) bool
    constraint_violation: np.ndarray | None = None  # (np, 1) float64
    nfev: int = 0
    random_population_index: np.ndarray | None = None  # (np,) int64
    rng: dict | None = None
    generations: tuple = ()  # GenerationStats.to_json() dicts
    cache: tuple = ()  # CandidateResult.to_json() dicts
    elapsed_s: float = 0.0
    extra: dict = field(default_factory=dict)


def rng_state(rng) -> dict:
    """JSON-able state of a numpy Generator or RandomState."""
    if isinstance(rng, np.random.Generator):
        return {"type": "Generator", "state": rng.bit_generator.state}
    name, keys, pos, has_gauss, gauss = rng.get_state()
    return {"type": "RandomState", "state": [name, keys.tolist(), int(pos), int(has_gauss), float(gauss)]}


def set_rng_state(rng, state: dict) -> None:
    """Restore :func:`rng_state` output into ``rng`` (of the same type)."""
    if state["type"] == "Generator":
        if not isinstance(rng, np.random.Generator):
            raise CheckpointError("checkpoint RNG is a numpy Generator but the solver's is not")
        rng.bit_generator.state = state["state"]
    else:
        name, keys, pos, has_gauss, gauss = state["state"]
        rng.set_state((name, np.asarray(keys, dtype=np.uint32), pos, has_gauss, gauss))


def capture(solver, *, fingerprint, generation, converged, generations, cache, elapsed_s) -> Checkpoint:
    """Snapshot a solver between generations (before the first one: only the fingerprint)."""
    if np.all(np.isinf(solver.population_energies)):
        return Checkpoint(fingerprint=fingerprint, generation=0, elapsed_s=float(elapsed_s))
    return Checkpoint(
        fingerprint=fingerprint, generation=int(generation), converged=bool(converged),
        population=np.array(solver.population, dtype=np.float64),
        population_energies=np.array(solver.population_energies, dtype=np.float64),
        feasible=np.array(solver.feasible, dtype=bool),
        constraint_violation=np.array(solver.constraint_violation, dtype=np.float64),
        nfev=int(solver._nfev), random_population_index=np.array(solver._random_population_index, dtype=np.int64),
        rng=rng_state(solver.random_number_generator), generations=tuple(generations), cache=tuple(cache),
        elapsed_s=float(elapsed_s))


def restore(solver, ck: Checkpoint) -> None:
    """Put a captured state back into a solver built with the same arguments."""
    if ck.population is None:
        return
    if ck.population.shape != solver.population.shape:
        raise CheckpointError(f"checkpoint population has shape {ck.population.shape}, the command needs "
                              f"{solver.population.shape}; resume with the original options")
    solver.population = ck.population.copy()
    solver.population_energies = ck.population_energies.copy()
    solver.feasible = ck.feasible.copy()
    solver.constraint_violation = ck.constraint_violation.copy()
    solver._nfev = ck.nfev
    solver._random_population_index = ck.random_population_index.copy()
    set_rng_state(solver.random_number_generator, ck.rng)


def _arr(a):
    return None if a is None else a.tolist()


def save(path: str | Path, ck: Checkpoint) -> None:
    """Write ``ck`` atomically (a reader or a crash never sees half a checkpoint)."""
    doc = {
        "format": FORMAT, "version": VERSION, "fingerprint": ck.fingerprint, "generation": ck.generation,
        "converged": ck.converged, "population": _arr(ck.population),
        "population_energies": _arr(ck.population_energies), "feasible": _arr(ck.feasible),
        "constraint_violation": _arr(ck.constraint_violation), "nfev": ck.nfev,
        "random_population_index": _arr(ck.random_population_index), "rng": ck.rng,
        "generations": list(ck.generations), "cache": list(ck.cache), "elapsed_s": ck.elapsed_s, "extra": ck.extra,
    }
    atomic.write_text(path, json.dumps(doc, allow_nan=False) + "\n")


def load(path: str | Path) -> Checkpoint:
    """Read a checkpoint file or a run folder holding one; :class:`CheckpointError` (one line) otherwise."""
    path = Path(path)
    if path.is_dir():
        path = path / FILENAME
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CheckpointError(f"no checkpoint at {path}: --resume takes a gripcad design run folder") from None
    except (OSError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {path} is unreadable ({type(exc).__name__}); start a new run") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise CheckpointError(f"{path} is not a gripcad DE checkpoint (format {FORMAT} v{VERSION})")

    def arr(key, dtype):
        v = doc.get(key)
        return None if v is None else np.asarray(v, dtype=dtype)

    try:
        return Checkpoint(
            fingerprint=doc["fingerprint"], generation=int(doc["generation"]), converged=bool(doc["converged"]),
            population=arr("population", np.float64), population_energies=arr("population_energies", np.float64),
            feasible=arr("feasible", bool), constraint_violation=arr("constraint_violation", np.float64),
            nfev=int(doc["nfev"]), random_population_index=arr("random_population_index", np.int64),
            rng=doc["rng"], generations=tuple(doc["generations"]), cache=tuple(doc["cache"]),
            elapsed_s=float(doc["elapsed_s"]), extra=dict(doc.get("extra", {})))
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {path} is incomplete ({exc}); start a new run") from None


def _diff(a, b, prefix=""):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            d = _diff(a.get(k), b.get(k), f"{prefix}{k}.")
            if d:
                return d
        return None
    if a != b:
        return f"{prefix.rstrip('.')}: checkpoint has {json.dumps(a)}, this command has {json.dumps(b)}"
    return None


def check_matches(ck: Checkpoint, fingerprint: dict) -> None:
    """Raise :class:`CheckpointError` naming the first setting that differs."""
    # JSON round trip so tuples/lists and ints/floats compare as they were stored
    d = _diff(ck.fingerprint, json.loads(json.dumps(fingerprint)))
    if d:
        raise CheckpointError(f"checkpoint does not match the command ({d}); resume with the original options")
