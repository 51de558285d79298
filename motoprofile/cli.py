"""``motoprofile``: one console script, one command group per package.

``motoprofile onboard ...``, ``motoprofile fleet ...``, ``motoprofile replay ...``
and ``motoprofile demo``. Every command has ``--help``. Errors a user can
cause (a bad file, a wrong option) print one line saying what to do and exit
with status 2; so does a command whose optional ``fleet`` extra is not
installed (httpx's CLI does the same for its extra). Anything else is a bug and
shows its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

__all__ = ["main"]

#: The command groups, in the order ``--help`` lists them; each module has ``register(sub)``.
_GROUPS = ("onboard.cli", "fleet.cli", "replay.cli", "motoprofile.demo.cli")

#: Top-level modules of the ``fleet`` extra (the service's server and database stack).
#: A command that needs one and finds it missing says how to install it, in one line,
#: instead of a traceback: an onboard unit installs motoprofile without them.
_FLEET_EXTRA_MODULES = frozenset({"alembic", "httptools", "sqlalchemy", "uvicorn", "uvloop"})


def build_parser() -> argparse.ArgumentParser:
    """The whole command tree."""
    parser = argparse.ArgumentParser(
        prog="motoprofile",
        description=(
            "Motorcycle durability engineering from onboard data: classify road "
            "roughness (ISO 8608) and curves from CAN signals, rank customers by "
            "damage score, rebuild the design-relevant customer's roads as "
            "virtual tracks."
        ),
        epilog=(
            "Start with 'motoprofile demo' (no hardware needed), then "
            "'motoprofile onboard classify --help'."
        ),
    )
    from onboard import __version__

    parser.add_argument("--version", action="version", version=f"motoprofile {__version__}")
    sub = parser.add_subparsers(dest="group", metavar="COMMAND", required=True)
    for name in _GROUPS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``motoprofile`` console script."""
    from onboard.errors import OnboardError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except OnboardError as exc:
        print(f"motoprofile: error: {exc}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        if (exc.name or "").partition(".")[0] not in _FLEET_EXTRA_MODULES:
            raise
        print(f"motoprofile: error: this command needs the fleet service's packages "
              f"({exc.name} is not installed): pip install 'motoprofile[fleet]'",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("motoprofile: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
