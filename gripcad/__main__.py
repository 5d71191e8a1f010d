"""`python -m gripcad` runs the CLI."""

from gripcad.cli import main

raise SystemExit(main())
