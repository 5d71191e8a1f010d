"""A part's mesh is a function of the solid and the fidelity alone, never of what the process meshed before."""

from __future__ import annotations

import numpy as np


def test_mesh_does_not_depend_on_an_earlier_finer_mesh():
    from gripcad import cad
    from gripcad.cad import TESSELLATION
    from gripcad.templates import load_template

    tpl = load_template("robotiq_like")
    build = tpl.build(tpl.PRESETS["baseline"], fidelity="optimiser")
    assert build.ok
    tol, ang = TESSELLATION["optimiser"]
    for name, solid in build.solids.items():
        first = cad.tessellate(solid, tol_mm=tol, ang_rad=ang, name=name)
        # a finer mesh in between (as an export at print fidelity does) must leave no trace
        fine_tol, fine_ang = TESSELLATION["print"]
        fine = cad.tessellate(solid, tol_mm=fine_tol * 0.5, ang_rad=fine_ang * 0.5, name=name)
        again = cad.tessellate(solid, tol_mm=tol, ang_rad=ang, name=name)
        assert len(fine.faces) >= len(first.faces), name
        assert np.array_equal(first.faces, again.faces) and np.array_equal(first.vertices, again.vertices), name
