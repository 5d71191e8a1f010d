"""Closing agrees with the paper-style reference closer of scripts/bench_grasps.py (1-degree steps, one fcl
collide per link per step) on the same true meshes and samples: verdicts, modes and final angles."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from gripcad.cad import mesh_parts
from gripcad.grasp import closing, quality
from gripcad.grasp.config import GraspConfig
from gripcad.objects import load_object
from gripcad.templates import load_template

MODE_NAMES = {closing.F_MISSED: "missed", closing.F_PINCH: "pinch", closing.F_ENCOMPASS: "encompassing",
              closing.F_BLOCKED: "blocked"}


def _reference_closer():
    path = Path(__file__).resolve().parents[2] / "scripts" / "bench_grasps.py"
    spec = importlib.util.spec_from_file_location("bench_grasps", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_grasps", mod)  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod.ReferenceCloser


@pytest.mark.parametrize("template", ["robotiq_like", "baxter_parallel"])
def test_closing_agrees_with_the_fcl_reference(template, egad_dir):
    tpl = load_template(template)
    params = tpl.PRESETS["baseline"]
    kin = tpl.kinematics(params)
    meshes = mesh_parts(tpl.build(params), "optimiser")
    obj = load_object("E1", egad_dir=egad_dir)
    cfg = GraspConfig(n_grasps=40, seed=7)
    model = closing.build_model(kin, meshes, cfg)
    closed = quality.close_object(model, obj, cfg)
    ref = _reference_closer()(kin, meshes, obj)
    n = len(closed.poses)
    assert n == 40
    modes_equal = angle_ok = verdict_equal = 0
    top = math.degrees(ref.q1[-1])  # the reference's 1-deg grid ends below q_max: compare on its range
    for s in range(n):
        st = ref.close_one(closed.poses[s])
        ours = [MODE_NAMES[m] for m in closed.result.finger_mode[s]]
        modes_equal += ours == [x[0] for x in st]
        ref_valid = all(x[0] in ("pinch", "encompassing") for x in st)
        verdict_equal += (closed.mode[s] < 2) == ref_valid
        # Both closers report the first state in contact on their grid: ours on 0.25 deg, the reference on
        # 1 deg (overshooting the true contact by [0, 1) deg), so exact detection puts ours within 1 deg of it.
        q_ours = np.degrees(np.concatenate([closed.result.q_spring_rad[s], closed.result.q_driver_rad[s]]))
        q_ref = np.degrees(np.array([x[1] for x in st] + [x[2] for x in st]))
        angle_ok += bool(np.all(np.abs(np.minimum(q_ours, top) - q_ref) <= 1.0))
    assert verdict_equal / n >= 0.98, verdict_equal / n
    assert modes_equal / n >= 0.9, modes_equal / n
    assert angle_ok / n >= 0.95, angle_ok / n  # the criterion
    if template == "baxter_parallel":
        assert all(m != closing.F_ENCOMPASS for m in closed.result.finger_mode.ravel())
    assert math.isfinite(float(closed.poses.sum()))
