"""``motoprofile fleet logs list|delete``: a customer's stored logs; erase logs."""

from __future__ import annotations

import argparse
from typing import Any

from fleet.cli._common import add_database_argument

DESCRIPTION = """\
Stored classified logs. 'list' shows a customer's logs (their ids, when they
started and were received, length); 'delete' erases logs: each one's data is
removed and its customer's totals and histograms are recomputed from the logs
left, exactly as if it had never been posted, and every running worker ranks
without it at its next ranking. A customer left without logs is erased (its
vehicle_id is not kept). A deleted log posted again later is stored as a new
upload.
"""

EPILOG = """\
examples:
  motoprofile fleet logs list bike-0042             # the log ids, oldest first
  motoprofile fleet logs delete LOG_ID [LOG_ID ...] --json

Exit status of delete: 0 when every LOG_ID was deleted, 1 when some were not
stored (the others are deleted all the same), 2 on a usage error.
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("logs", help="list a customer's stored logs, erase logs",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    add_database_argument(p)
    actions = p.add_subparsers(dest="logs_action", metavar="ACTION", required=True)
    ls = actions.add_parser(
        "list", help="a customer's logs, oldest first",
        description="A customer's stored logs, oldest start first. --json prints "
                    "{\"vehicle_id\", \"logs\": [{\"log_id\", \"start_time\", \"duration_s\", "
                    "\"distance_m\", \"records\", \"received_at\"}]}.")
    ls.add_argument("vehicle_id")
    ls.add_argument("--json", action="store_true", help="print one JSON document")
    add_database_argument(ls)
    rm = actions.add_parser(
        "delete", help="erase logs, keeping every aggregate exact",
        description="Erase each LOG_ID (see 'motoprofile fleet logs --help'). --json prints "
                    "{\"deleted\": [{\"log_id\", \"vehicle_id\", \"logs_left\"}], "
                    "\"not_found\": [LOG_ID, ...]}.")
    rm.add_argument("log_ids", nargs="+", metavar="LOG_ID")
    rm.add_argument("--json", action="store_true", help="print one JSON document")
    add_database_argument(rm)
    return p


def run(args: argparse.Namespace) -> int:
    from fleet.cli._common import erase_each, iso_time, open_database
    from fleet.services.customers import customer_logs
    from fleet.services.erasure import delete_log
    from onboard.outfiles import print_json

    db = open_database(args)
    try:
        if args.logs_action == "list":
            logs = customer_logs(db, args.vehicle_id)
            if args.json:
                print_json({"vehicle_id": args.vehicle_id, "logs": [
                    {"log_id": g.log_id, "start_time": iso_time(g.start_time),
                     "duration_s": g.duration_s, "distance_m": g.distance_m,
                     "records": g.records, "received_at": iso_time(g.received_at)}
                    for g in logs]})
            else:
                for g in logs:
                    print(f"{g.log_id:<38} {iso_time(g.start_time)}  {g.duration_s / 60:8.1f} "
                          f"min {g.distance_m / 1000:9.2f} km")
            return 0

        def erase(log_id: str) -> dict[str, Any]:
            e = delete_log(db, log_id)
            return {"log_id": log_id, "vehicle_id": e.vehicle_id, "logs_left": e.logs_left}

        return erase_each(args.log_ids, erase, args.json,
                          lambda d: f"deleted {d['log_id']} of {d['vehicle_id']} "
                                    f"({d['logs_left']} logs left)",
                          lambda log_id: f"no log {log_id} is stored")
    finally:
        db.dispose()
