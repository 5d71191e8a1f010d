"""Pose sampling over the parallel stroke and the encompassing (curl) range, dense enough that no collision
slips between two sampled poses.

Why this density is enough
--------------------------
Between two poses T1, T2 of a rigid part the displacement of a part point p, ``d(p) = (R2 - R1) p + (t2 - t1)``,
is affine in p, so its norm is convex in p and its maximum over the part is reached at a corner of the part's
bounding box. ``D = max_corners |T2 c - T1 c|`` therefore bounds how far ANY mesh point moved. We measure D for
every instance on a coarse driver-angle grid, then split each coarse interval into
``ceil(SAFETY * D / (tol / 2))`` equal steps. The linkage is smooth and the coarse steps are small (a few
hundredths of a rad), so the chord D is within a few percent of the arc; SAFETY = 1.5 covers that.
Every point of every part then moves at most tol/2 between consecutive samples, so the RELATIVE motion of any
pair is at most tol. If some point x of part A were inside part B by a depth > tol at an unsampled state, then
at the nearest sample x is still inside B (it moved at most tol relative to B): every interference deeper than
``motion_tol_mm`` is seen at a sample. Shallower grazes are below the tolerance by construction, and the
``min_part_clearance_mm`` check (distance at every sample) flags parts that pass that close.

The encompassing range is two-dimensional (blocked proximal angle x driver angle). ``gripcad check`` samples it
densely along both axes (``n_block_angles = 0``, see :func:`encompassing_poses`), so the bound holds there too;
the optimiser's default samples 3 blocked angles, each over the whole curl range, and says so in its config.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SAFETY = 1.5


@dataclass(frozen=True)
class PoseSet:
    """Sampled states of one mode and the poses of every instance at them."""

    mode: str  # "parallel" | "encompassing"
    q_driver_rad: np.ndarray  # (m,)
    q_spring_rad: np.ndarray  # (m,)
    poses: np.ndarray  # (I, m, 4, 4) instance rows in the order of ``names``
    names: tuple[str, ...]


def stack_poses(pose_dict: dict[str, np.ndarray], names, m: int) -> np.ndarray:
    """{instance: (m, 4, 4) or (4, 4)} -> (I, m, 4, 4) in ``names`` order (static poses are broadcast)."""
    out = np.empty((len(names), m, 4, 4))
    for r, n in enumerate(names):
        T = np.asarray(pose_dict[n], dtype=np.float64)
        out[r] = T if T.ndim == 3 else T[None]
    return out


def max_corner_step(corners: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Max displacement (mm) of any bounding-box corner of any instance between consecutive poses.

    corners : (I, 8, 3); poses : (I, m, 4, 4). Returns (m - 1,) (NaN where a pose is unreachable).
    """
    w = np.einsum("imab,icb->imca", poses[..., :3, :3], corners) + poses[:, :, None, :3, 3]  # (I, m, 8, 3)
    step = np.linalg.norm(np.diff(w, axis=1), axis=-1)  # (I, m-1, 8)
    return step.max(axis=(0, 2))


def refine(q: np.ndarray, step_mm: np.ndarray, tol_mm: float, max_sub: int = 200) -> np.ndarray:
    """Split interval k of the coarse grid ``q`` (n,) into ceil(SAFETY * step_k / (tol/2)) equal steps.

    step_mm : (n - 1,) max point displacement per coarse interval; NaN intervals are not refined.
    """
    step = np.nan_to_num(step_mm, nan=0.0)
    n_sub = np.clip(np.ceil(SAFETY * step / (0.5 * tol_mm)), 1, max_sub).astype(np.int64)
    parts = [np.linspace(q[k], q[k + 1], n_sub[k], endpoint=False) for k in range(len(q) - 1)]
    return np.concatenate(parts + [q[-1:]])


def sample_mode(poses_fn, corners: np.ndarray, names, q_lo: float, q_hi: float, *, tol_mm: float,
                n_coarse: int) -> tuple[np.ndarray, np.ndarray]:
    """Refined grid over [q_lo, q_hi] and the poses there. ``poses_fn(q (m,)) -> {instance: (m, 4, 4)}``."""
    if not q_hi > q_lo:
        q = np.array([q_lo])
        return q, stack_poses(poses_fn(q), names, 1)
    qc = np.linspace(q_lo, q_hi, max(int(n_coarse), 2))
    pc = stack_poses(poses_fn(qc), names, qc.size)
    q = refine(qc, max_corner_step(corners, pc), tol_mm)
    return q, stack_poses(poses_fn(q), names, q.size)


def parallel_poses(kin, corners, names, q_hi: float, *, tol_mm: float, n_coarse: int,
                   world: np.ndarray | None = None) -> PoseSet:
    """Parallel (free-space) mode, q_spring == q_driver, over [q_lo_limit, q_hi]."""
    q_lo = float(kin.q_limits_rad[0])

    def fn(q):
        return kin.assembly_poses(q, q)

    q, P = sample_mode(fn, corners, names, q_lo, q_hi, tol_mm=tol_mm, n_coarse=n_coarse)
    return PoseSet("parallel", q, q.copy(), _apply(world, P), tuple(names))


def encompassing_poses(kin, corners, names, q_block_hi: float, *, tol_mm: float, n_coarse: int, n_block: int,
                       world: np.ndarray | None = None, block_grid: np.ndarray | None = None) -> PoseSet:
    """Encompassing mode: the proximal link blocked at angles over [q_lo, q_block_hi], the driver going on from
    there by up to ``curl_limit_rad`` (and at most to the driver limit).

    ``n_block > 0``: that many blocked angles spread evenly, each curl sweep refined by the displacement rule
    (the optimiser's default: between two blocked angles the density argument above does not hold).
    ``n_block <= 0``: dense in both directions (the reviewer's ``gripcad check``): the blocked angles are
    ``block_grid`` (the refined parallel-mode grid, where every point moves <= tol/2 per step) and every curl
    sweep uses one uniform grid as fine as the finest any probe block needs, so the displacement bound holds
    along both axes of the (q_spring, q_driver) region.
    """
    q_lo, q_max = float(kin.q_limits_rad[0]), float(kin.q_limits_rad[1])
    curl = float(kin.curl_limit_rad)
    if n_block <= 0 and block_grid is not None and block_grid.size > 1:
        qs_grid = block_grid[block_grid < min(q_block_hi, q_max)]
        qs_grid = qs_grid if qs_grid.size else block_grid[:1]
        n_int = max(n_coarse // 2, 2)
        n_sub = 1
        for qs in qs_grid[np.unique(np.linspace(0, qs_grid.size - 1, 5).astype(np.int64))]:
            hi = min(qs + curl, q_max)
            qc = np.linspace(qs, hi, n_int + 1)
            pc = stack_poses(kin.assembly_poses(qc, np.full_like(qc, qs)), names, qc.size)
            step = np.nan_to_num(max_corner_step(corners, pc), nan=0.0)
            n_sub = max(n_sub, int(np.ceil(SAFETY * step.max() / (0.5 * tol_mm))))
        frac = np.linspace(0.0, 1.0, n_int * min(n_sub, 200) + 1)
        qs_all = np.repeat(qs_grid, frac.size)
        span = np.minimum(qs_grid + curl, q_max) - qs_grid
        qd_all = (qs_grid[:, None] + frac[None, :] * span[:, None]).ravel()
        P = stack_poses(kin.assembly_poses(qd_all, qs_all), names, qd_all.size)
        return PoseSet("encompassing", qd_all, qs_all, _apply(world, P), tuple(names))
    qs_all, qd_all, P_all = [], [], []
    hi_block = max(q_block_hi, q_lo)
    # blocked angles strictly below the closing angle, so that every block has a curl range left
    for qs in q_lo + (hi_block - q_lo) * np.arange(max(int(n_block), 1)) / max(int(n_block), 1):
        hi = min(qs + curl, q_max)

        def fn(qd, qs=qs):
            return kin.assembly_poses(qd, np.full_like(qd, qs))

        qd, P = sample_mode(fn, corners, names, qs, hi, tol_mm=tol_mm, n_coarse=max(n_coarse // 2, 2))
        qs_all.append(np.full_like(qd, qs))
        qd_all.append(qd)
        P_all.append(P)
    P = np.concatenate(P_all, axis=1)
    return PoseSet("encompassing", np.concatenate(qd_all), np.concatenate(qs_all), _apply(world, P), tuple(names))


def _apply(world: np.ndarray | None, P: np.ndarray) -> np.ndarray:
    """Left-multiply every pose by a rigid ``world`` (4, 4) transform (None: identity)."""
    if world is None:
        return P
    return np.einsum("ab,imbc->imac", np.asarray(world, dtype=np.float64), P)
