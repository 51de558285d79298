"""``motoprofile fleet matrices import|export|list``: damage-score matrices."""

from __future__ import annotations

import argparse

from fleet.cli._common import add_database_argument

DESCRIPTION = """\
Damage-score matrices (motoprofile.damage-matrix/1 JSON, from an MBS tool or
from replay's built-in model). A stored matrix belongs to a series: its load
and its statistic (median, min or max of the per-second damages in a cell,
thesis Table 4.7). Each import that changes a series adds its next version;
importing a load's min matrix never replaces its median one, and 'fleet rank'
uses the median unless told --statistic.
"""

EPILOG = """\
examples:
  motoprofile replay damage-matrix -o matrices/
  motoprofile fleet matrices import matrices/*.json     # median, min and max of every load
  motoprofile fleet matrices list
  motoprofile fleet matrices list --json
  motoprofile fleet matrices export fz_front_n --statistic max -o fz_front_n.max.json
"""

STATISTICS = ("median", "min", "max")


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("matrices", help="import, export or list damage-score matrices",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    add_database_argument(p)
    actions = p.add_subparsers(dest="matrices_action", metavar="ACTION", required=True)
    i = actions.add_parser("import", help="store matrix files as the newest versions of "
                                          "their series (load, statistic)")
    i.add_argument("files", nargs="+", metavar="FILE.json")
    add_database_argument(i)
    e = actions.add_parser("export", help="write a stored matrix to a file")
    e.add_argument("load")
    e.add_argument("-o", "--output", required=True, metavar="FILE.json")
    e.add_argument("--statistic", choices=STATISTICS, default="median",
                   help="which series (default: %(default)s)")
    e.add_argument("--version", type=int, help="a given version (default: the newest)")
    add_database_argument(e)
    ls = actions.add_parser(
        "list", help="the newest version of every series",
        description="One line per series (load, statistic): kind, newest version, source. "
                    "--json prints the GET /v1/damage-matrices document instead.")
    ls.add_argument("--statistic", choices=STATISTICS,
                    help="only the series of this statistic")
    ls.add_argument("--json", action="store_true",
                    help='print {"matrices": [{"load", "statistic", "kind", "version", '
                         '"created_at", "matrix"}]} (as GET /v1/damage-matrices)')
    add_database_argument(ls)
    return p


def run(args: argparse.Namespace) -> int:
    from fastapi.encoders import jsonable_encoder

    from fleet.api.matrices import matrix_list_json
    from fleet.cli._common import open_database
    from fleet.services.matrices import get_matrix, list_matrices, put_matrix
    from onboard.damage_matrix import read_damage_matrix, to_json_dict, write_damage_matrix
    from onboard.outfiles import print_json

    db = open_database(args)
    try:
        if args.matrices_action == "import":
            for f in args.files:
                m = read_damage_matrix(f)
                stored = put_matrix(db, m.load, to_json_dict(m))
                what = "stored as version" if stored.created else "unchanged, version"
                print(f"{f}: {m.load} {m.statistic} ({m.kind}) {what} {stored.version}")
        elif args.matrices_action == "export":
            stored = get_matrix(db, args.load, args.version, args.statistic)
            write_damage_matrix(args.output, stored.matrix)
            print(f"wrote {args.load} {args.statistic} version {stored.version} to "
                  f"{args.output}")
        elif args.json:
            print_json(jsonable_encoder(matrix_list_json(list_matrices(db, args.statistic))))
        else:
            for s in list_matrices(db, args.statistic):
                print(f"{s.matrix.load:<24} {s.matrix.statistic:<7} {s.matrix.kind:<9} "
                      f"v{s.version:<4} {s.matrix.source}")
    finally:
        db.dispose()
    return 0
