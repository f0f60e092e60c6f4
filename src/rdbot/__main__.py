"""`python -m rdbot`: the same as the `rdbot` command."""

from rdbot.cli import main

raise SystemExit(main())
