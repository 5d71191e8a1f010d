"""Helpers shared by the subcommand modules (argument groups, JSON output). No heavy imports."""

from __future__ import annotations

import json
import sys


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
