"""``motoprofile onboard upload``: send the spooled classified logs to the fleet service."""

from __future__ import annotations

import argparse

from onboard.outfiles import print_json

DESCRIPTION = """\
Post every classified log in SPOOL (a directory of <log_id>.json files, as
the onboard spool writes them) to the fleet service, oldest first. A log
leaves the spool only when the fleet answers 201 (stored) or 200 (already
stored). Logs the fleet refuses for good (409 same id with other content,
403, 413, 422 ...) go to SPOOL/quarantine/ with the reason in
<log_id>.reason.txt. Busy or unreachable fleets (429, 5xx, network errors)
are retried with full-jitter exponential backoff, honouring Retry-After.

Exit status: 0 when the spool is empty (apart from quarantine), 1 when logs
are left for the next run, 2 on a usage error or a refused token.
"""

EPILOG = """\
examples:
  motoprofile fleet token create --scope vehicle --vehicle bike-0042 --output bike.token
  motoprofile onboard upload --fleet http://127.0.0.1:8000 --token-file bike.token spool/
  motoprofile onboard upload --fleet https://fleet.example.com --token-file bike.token spool/

The token goes with every post: a plain http:// fleet on another machine is
refused (the token would cross the network readable by anyone on the way)
unless --insecure-http says the network is trusted. Put TLS in front of the
fleet service and use https://.
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("upload", help="send spooled classified logs to the fleet service",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("spool", metavar="SPOOL", help="the spool directory")
    p.add_argument("--fleet", required=True, metavar="URL",
                   help="base URL of the fleet service, e.g. http://127.0.0.1:8000")
    p.add_argument("--token-file", required=True, metavar="FILE",
                   help="file holding a vehicle token (motoprofile fleet token create)")
    p.add_argument("--insecure-http", action="store_true",
                   help="allow a plain http:// --fleet on another machine (default: only "
                        "https:// or this machine: localhost, 127.0.0.1, ::1)")
    p.add_argument("--max-attempts", type=int, default=8,
                   help="posts per log before giving up for this run (default: %(default)s)")
    p.add_argument("--max-delay-s", type=float, default=300.0,
                   help="longest wait between retries in s (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    from onboard.spool import Spool
    from onboard.uploader import Uploader, UploadPolicy, read_token_file

    token = read_token_file(args.token_file)
    policy = UploadPolicy(max_attempts=args.max_attempts, max_delay_s=args.max_delay_s,
                          base_delay_s=min(1.0, args.max_delay_s))
    with Uploader(args.fleet, token, policy, insecure_http=args.insecure_http) as up:
        report = up.upload_spool(Spool(args.spool))
    if args.json:
        print_json({"uploaded": list(report.uploaded),
                    "already_stored": list(report.already_stored),
                    "quarantined": [{"log_id": i, "reason": r} for i, r in report.quarantined],
                    "left_in_spool": report.left_in_spool, "attempts": report.attempts,
                    "stopped_reason": report.stopped_reason})
    else:
        for line in report.lines():
            print(line)
    return 1 if report.left_in_spool else 0
