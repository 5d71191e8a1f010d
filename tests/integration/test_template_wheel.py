"""The installed wheel ships the templates (pyproject force-includes templates/ as gripcad/_templates)."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_wheel_contains_every_template_folder(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "-w", str(tmp_path), str(REPO)], check=True, capture_output=True, text=True)
    wheels = list(tmp_path.glob("gripcad-*.whl"))
    assert len(wheels) == 1
    names = set(zipfile.ZipFile(wheels[0]).namelist())
    folders = [p.name for p in (REPO / "templates").iterdir() if (p / "template.py").is_file()]
    assert {"robotiq_like", "baxter_parallel"} <= set(folders)
    for t in folders:
        for f in ("template.py", "README.md", "CHANGELOG.md", "baseline.png"):
            assert f"gripcad/_templates/{t}/{f}" in names, f"{t}/{f} missing from the wheel"
    assert "gripcad/templates.py" in names
