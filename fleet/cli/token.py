"""``motoprofile fleet token create|list|revoke``: API tokens."""

from __future__ import annotations

import argparse
import sys

from fleet.cli._common import add_database_argument

EPILOG = """\
examples:
  motoprofile fleet token create --scope admin --output admin.token
  motoprofile fleet token create --scope vehicle --vehicle bike-0042 --output bike.token
  motoprofile fleet token list
  motoprofile fleet token list --json

--output writes the token to a new file that only you may read (mode 0600),
which a shell redirection (> admin.token) does not: that file is 0644 under
the usual umask, readable by every user of the machine.
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("token", help="create, list or revoke API tokens", epilog=EPILOG,
                       description="Tokens are stored hashed; 'create' prints the new token "
                                   "alone on stdout, once.",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    add_database_argument(p)
    actions = p.add_subparsers(dest="token_action", metavar="ACTION", required=True)
    c = actions.add_parser("create", help="create a token and print it")
    c.add_argument("--scope", required=True, choices=["vehicle", "analyst", "admin"],
                   help="vehicle: post logs for --vehicle only; analyst: read; admin: all")
    c.add_argument("--vehicle", metavar="ID", help="the vehicle_id a vehicle token posts for")
    c.add_argument("--label", default="", help="a note stored with the token")
    c.add_argument("-o", "--output", metavar="FILE",
                   help="write the token to FILE (created readable by you only, 0600) "
                        "instead of printing it")
    c.add_argument("--force", action="store_true",
                   help="with --output: replace FILE if it exists")
    add_database_argument(c)
    ls = actions.add_parser(
        "list", help="list tokens (never their secrets)",
        description="Every token, active or revoked, without its secret. --json prints what "
                    "GET /v1/tokens answers: [{\"id\", \"scope\", \"vehicle_id\", "
                    "\"label\", \"created_at\", \"revoked_at\"}].")
    ls.add_argument("--json", action="store_true", help="print one JSON document")
    add_database_argument(ls)
    r = actions.add_parser("revoke", help="revoke a token by its id")
    r.add_argument("id", type=int)
    add_database_argument(r)
    return p


def run(args: argparse.Namespace) -> int:
    from fleet.cli._common import open_database
    from fleet.services.auth import create_token, list_tokens, revoke_token

    out = None
    if args.token_action == "create" and args.output:
        out = _PrivateFile(args.output, args.force)  # refused before a token exists
    db = open_database(args)
    try:
        if args.token_action == "create":
            new = create_token(db, args.scope, args.vehicle, args.label)
            if out is None:
                print(new.token)
            else:
                out.write(new.token + "\n")
                out = None
                print(f"wrote the new {new.info.scope} token (id {new.info.id}) to "
                      f"{args.output}, readable by you only", file=sys.stderr)
        elif args.token_action == "list" and args.json:
            from fleet.cli._common import token_json
            from onboard.outfiles import print_json

            print_json([token_json(t) for t in list_tokens(db)])
        elif args.token_action == "list":
            for t in list_tokens(db):
                state = f"revoked {t.revoked_at:%Y-%m-%d}" if t.revoked_at else "active"
                print(f"{t.id:>5}  {t.scope:<8} {t.vehicle_id or '-':<24} {state:<18} "
                      f"{t.label}")
        else:
            revoke_token(db, args.id)
            print(f"token {args.id} revoked")
    finally:
        if out is not None:
            out.discard()
        db.dispose()
    return 0


class _PrivateFile:
    """A new file of mode 0600 for a secret, made before the secret exists.

    Without ``force`` the file is created at once (``O_EXCL``: never over an existing
    file, nor through a symlink); with it the secret goes to a private temporary file
    beside it that replaces the old one when written.
    """

    def __init__(self, path: str, force: bool) -> None:
        import os
        import tempfile

        from fleet.errors import FleetConfigError

        self.path = path
        self.temporary: str | None = None
        try:
            if force:
                folder = os.path.dirname(os.path.abspath(path))
                self.fd, self.temporary = tempfile.mkstemp(dir=folder, prefix=".token-")
            else:
                self.fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:
            raise FleetConfigError(f"{path} exists; give another --output file, or --force "
                                   "to replace it") from None
        except OSError as exc:
            raise FleetConfigError(f"cannot create {path}: {exc.strerror or exc}") from None

    def write(self, text: str) -> None:
        import os

        os.write(self.fd, text.encode("utf-8"))
        os.fsync(self.fd)
        os.close(self.fd)
        if self.temporary is not None:
            os.replace(self.temporary, self.path)

    def discard(self) -> None:
        """Nothing was written (the token was not created): remove the empty file."""
        import os

        os.close(self.fd)
        os.unlink(self.temporary or self.path)
