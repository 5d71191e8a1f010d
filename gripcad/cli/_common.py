"""Helpers shared by the subcommand modules (argument groups, JSON output). No heavy imports."""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass


def add_json_flag(parser) -> None:
    parser.add_argument("--json", action="store_true",
                        help="print one JSON document on stdout and nothing else there")


def print_json(obj) -> None:
    """Print ``obj`` as the single JSON document on stdout."""
    json.dump(obj, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")
    sys.stdout.flush()


def info(msg: str, *, quiet: bool = False) -> None:
    """Human progress/info goes to stderr so that stdout stays clean for --json."""
    if not quiet:
        print(msg, file=sys.stderr)


# --- object options (owned by the objects library; reused by info/evaluate/design) -------------------------


@dataclass(frozen=True)
class ObjectOptions:
    """How objects are found, read and scaled (``gripcad.objects.load_object`` keyword arguments)."""

    egad_dir: str | None = None  # folder with A0.obj..G6.obj (else GRIPCAD_EGAD_DIR, the cache, a download)
    units: str = "mm"  # unit of a mesh file given by path: mm | cm | m | in
    scale: float | None = None  # explicit uniform factor; None = EGAD rule at width_mm
    width_mm: float = 85.0  # gripper opening W of the EGAD rule, mm
    mass_kg: float = 0.25  # assumed object mass, kg

    def load(self, name_or_path: str, *, download: bool = True):
        """Load one object with these options (imports the object library lazily)."""
        from gripcad.objects import load_object

        return load_object(name_or_path, egad_dir=self.egad_dir, units=self.units, scale=self.scale,
                           width_mm=self.width_mm, mass_kg=self.mass_kg, download=download)


def add_object_options(parser) -> None:
    """Add --egad-dir, --object-units, --object-scale, --object-width-mm, --object-mass-kg to ``parser``."""
    g = parser.add_argument_group("objects")
    g.add_argument("--egad-dir", metavar="DIR", default=None,
                   help="folder with the EGAD eval meshes A0.obj..G6.obj (default: $GRIPCAD_EGAD_DIR, then the "
                        "user cache, then a download)")
    g.add_argument("--object-units", choices=("mm", "cm", "m", "in"), default="mm",
                   help="length unit of a mesh file given by path (default mm; never guessed)")
    g.add_argument("--object-scale", type=float, default=None, metavar="FACTOR",
                   help="explicit uniform scale factor (overrides the EGAD rule)")
    g.add_argument("--object-width-mm", type=float, default=85.0, metavar="MM",
                   help="gripper opening W for EGAD's scaling rule (largest OBB side = W, smallest <= 0.8 W); "
                        "default 85")
    g.add_argument("--object-mass-kg", type=float, default=0.25, metavar="KG",
                   help="assumed object mass (default 0.25 kg, the paper's)")


def object_options(args) -> ObjectOptions:
    """The :class:`ObjectOptions` from parsed arguments (validated; a bad value raises a one-line UserError)."""
    import math

    from gripcad.errors import UserError

    for flag, value in (("--object-scale", args.object_scale), ("--object-width-mm", args.object_width_mm),
                        ("--object-mass-kg", args.object_mass_kg)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise UserError(f"{flag} must be a positive number, got {value}")
    return ObjectOptions(egad_dir=args.egad_dir, units=args.object_units, scale=args.object_scale,
                         width_mm=args.object_width_mm, mass_kg=args.object_mass_kg)


def add_design_source_options(parser) -> None:
    """``--template`` and one of ``--preset`` / ``--params``: which design a command works on (build, check)."""
    parser.add_argument("--template", default="robotiq_like", help="template name or folder (default robotiq_like)")
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--preset", default=None, help="a preset of the template (default baseline)")
    g.add_argument("--params", metavar="FILE.toml", default=None,
                   help="params file (TOML, keys at top level, on top of the baseline)")


def design_source_name(args) -> str:
    """The design's short name for output folders: the params file's stem, else the preset (default baseline)."""
    from pathlib import Path

    return Path(args.params).stem if args.params else (args.preset or "baseline")


def load_design_source(args):
    """(template module, Params) for the options of :func:`add_design_source_options`; one-line errors."""
    from gripcad.templates import load_template, resolve_params

    tpl = load_template(args.template)
    return tpl, resolve_params(tpl, preset=args.preset, params_file=args.params)
