"""``motoprofile fleet customers list|show|profile|delete``."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from fleet.cli._common import add_database_argument

if TYPE_CHECKING:
    from fleet.db.engine import Database


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("customers", help="list customers, show one, write a profile, erase",
                       description="Customers are vehicles with at least one stored log.")
    add_database_argument(p)
    actions = p.add_subparsers(dest="customers_action", metavar="ACTION", required=True)
    ls = actions.add_parser(
        "list", help="one line per customer, or --json",
        description="Customers in vehicle_id order, a page at a time. --json prints "
                    "what GET /v1/customers answers: {\"customers\": [{\"vehicle_id\", "
                    "\"logs\", \"records\", \"duration_s\", \"distance_m\", "
                    "\"first_start_time\", \"last_start_time\"}], \"next_after\"}; "
                    "pass next_after to --after for the next page (null: no more).")
    ls.add_argument("--limit", type=int, default=100,
                    help="customers per page (default: %(default)s)")
    ls.add_argument("--after", metavar="VEHICLE_ID", help="start after this vehicle_id")
    ls.add_argument("--json", action="store_true", help="print one JSON document")
    add_database_argument(ls)
    sh = actions.add_parser("show", help="a customer's totals and histograms as JSON")
    sh.add_argument("vehicle_id")
    add_database_argument(sh)
    rm = actions.add_parser(
        "delete", help="erase customers: every log of the vehicle, its totals, its pseudonym",
        description="Erase each customer: every stored log of the vehicle is deleted and "
                    "the customer with its vehicle_id is gone from listings and rankings "
                    "(every running worker's too, at its next ranking). The vehicle's API "
                    "tokens stay valid until revoked ('fleet token list', 'fleet token "
                    "revoke ID'); a log it posts afterwards makes a new customer. --json "
                    "prints {\"deleted\": [{\"vehicle_id\", \"deleted_logs\", "
                    "\"log_ids\"}], \"not_found\": [VEHICLE_ID, ...]}. Exit status 1 when "
                    "some were not found (the others are erased all the same).")
    rm.add_argument("vehicle_ids", nargs="+", metavar="VEHICLE_ID")
    rm.add_argument("--json", action="store_true", help="print one JSON document")
    add_database_argument(rm)
    pr = actions.add_parser("profile", help="write the customer-profile document replay reads")
    pr.add_argument("vehicle_id")
    pr.add_argument("-o", "--output", required=True, metavar="FILE.json")
    add_database_argument(pr)
    return p


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from fleet.cli._common import open_database, summary_json
    from fleet.errors import FleetConfigError
    from fleet.services.customers import customer_detail, customer_profile, list_customers
    from onboard.outfiles import print_json

    db = open_database(args)
    try:
        if args.customers_action == "list":
            if args.limit < 1:
                raise FleetConfigError("--limit must be at least 1")
            page = list_customers(db, args.limit, args.after)
            if args.json:
                print_json({"customers": [summary_json(c) for c in page],
                            "next_after": page[-1].vehicle_id if len(page) == args.limit
                            else None})
            else:
                for c in page:
                    print(f"{c.vehicle_id:<28} {c.logs:>6} logs "
                          f"{c.duration_s / 3600:>9.1f} h {c.distance_m / 1000:>10.1f} km")
        elif args.customers_action == "show":
            c, h, unmeasured = customer_detail(db, args.vehicle_id)
            lon = {"longitudinal": h.longitudinal.to_json()} if h.longitudinal else {}
            print_json({**summary_json(c),
                        "histograms": {"vertical": h.vertical.to_json(),
                                       "lateral": h.lateral.to_json(), **lon},
                        "unmeasured_longitudinal_s": unmeasured})
        elif args.customers_action == "delete":
            return _delete(db, args)
        else:
            doc = customer_profile(db, args.vehicle_id)
            Path(args.output).write_text(json.dumps(doc, allow_nan=False), encoding="utf-8")
            print(f"wrote the profile of {args.vehicle_id} ({doc['totals']['logs']} logs) "
                  f"to {args.output}")
    finally:
        db.dispose()
    return 0


def _delete(db: Database, args: argparse.Namespace) -> int:
    from fleet.cli._common import erase_each
    from fleet.services.erasure import delete_customer

    def erase(vehicle_id: str) -> dict[str, Any]:
        e = delete_customer(db, vehicle_id)
        return {"vehicle_id": vehicle_id, "deleted_logs": len(e.log_ids),
                "log_ids": list(e.log_ids)}

    return erase_each(args.vehicle_ids, erase, args.json,
                      lambda d: f"erased {d['vehicle_id']}: {d['deleted_logs']} logs deleted",
                      lambda vehicle_id: f"no customer {vehicle_id}")
