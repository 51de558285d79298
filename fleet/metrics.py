"""In-process counters for the ``/v1/metrics`` endpoint (Prometheus text format 0.0.4).

Per worker process: each worker counts its own requests (Prometheus sums
them when it scrapes each worker; behind one port the figures are those of
the worker that answered). Thread-safe. Imports the standard library only.
"""

from __future__ import annotations

import math
import threading
from collections import defaultdict

__all__ = ["LATENCY_BUCKETS_S", "Metrics"]

LATENCY_BUCKETS_S = (0.005, 0.01, 0.025, 0.05, 0.1, 0.2, 0.5, 1.0, 2.5, 5.0)


def _labels(**kw: str) -> str:
    def esc(v: str) -> str:
        return v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")

    return "{" + ",".join(f'{k}="{esc(v)}"' for k, v in kw.items()) + "}"


class Metrics:
    """Request counts and latencies by route and status; log outcomes."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._requests: dict[tuple[str, str, str], int] = defaultdict(int)
        self._buckets: dict[tuple[str, str], list[int]] = {}
        self._sum_s: dict[tuple[str, str], float] = defaultdict(float)
        self._count: dict[tuple[str, str], int] = defaultdict(int)
        self._logs: dict[str, int] = defaultdict(int)

    def observe_request(self, method: str, route: str, status: int, seconds: float) -> None:
        key = (method, route)
        with self._lock:
            self._requests[(method, route, str(status))] += 1
            b = self._buckets.setdefault(key, [0] * len(LATENCY_BUCKETS_S))
            for i, edge in enumerate(LATENCY_BUCKETS_S):
                if seconds <= edge:
                    b[i] += 1
            self._sum_s[key] += seconds
            self._count[key] += 1

    def observe_log(self, outcome: str) -> None:
        """``outcome``: created, unchanged, conflict, invalid, forbidden."""
        with self._lock:
            self._logs[outcome] += 1

    def render(self, gauges: dict[str, float]) -> str:
        """The text exposition, with ``gauges`` (name -> value) appended."""
        out = ["# HELP motoprofile_http_requests_total HTTP requests by route and status.",
               "# TYPE motoprofile_http_requests_total counter"]
        with self._lock:
            for (m, r, s), n in sorted(self._requests.items()):
                lab = _labels(method=m, route=r, status=s)
                out.append(f"motoprofile_http_requests_total{lab} {n}")
            out += ["# HELP motoprofile_http_request_duration_seconds Request latency.",
                    "# TYPE motoprofile_http_request_duration_seconds histogram"]
            for (m, r), b in sorted(self._buckets.items()):
                for edge, n in zip(LATENCY_BUCKETS_S, b, strict=True):
                    lab = _labels(method=m, route=r, le=f"{edge:g}")
                    out.append(f"motoprofile_http_request_duration_seconds_bucket{lab} {n}")
                lab = _labels(method=m, route=r, le="+Inf")
                out.append(f"motoprofile_http_request_duration_seconds_bucket{lab} "
                           f"{self._count[(m, r)]}")
                lab = _labels(method=m, route=r)
                out.append(f"motoprofile_http_request_duration_seconds_sum{lab} "
                           f"{self._sum_s[(m, r)]:.6f}")
                out.append(f"motoprofile_http_request_duration_seconds_count{lab} "
                           f"{self._count[(m, r)]}")
            out += ["# HELP motoprofile_logs_posted_total Posted classified logs by outcome.",
                    "# TYPE motoprofile_logs_posted_total counter"]
            for outcome, n in sorted(self._logs.items()):
                out.append(f"motoprofile_logs_posted_total{_labels(outcome=outcome)} {n}")
        for name, value in gauges.items():
            text = "NaN" if math.isnan(value) else f"{value:g}"  # Prometheus spells it so
            out += [f"# TYPE {name} gauge", f"{name} {text}"]
        return "\n".join(out) + "\n"
