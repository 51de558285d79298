"""The uploader: classified logs from the spool to the fleet service, with retries.

Takes the logs of an :class:`onboard.spool.Spool` oldest first and posts each
to ``POST {fleet}/v1/logs`` with a bearer token. What each answer does:

==============================  ==============================================
201 created, 200 already stored  removed from the spool (the only way a log
                                 leaves it, besides quarantine)
409, 403, 413, 422, other 4xx    moved to ``quarantine/`` with the status and
                                 the fleet's message as the reason: sending it
                                 again cannot succeed
429, 408, 5xx, network errors    retried after a delay: the ``Retry-After``
                                 header if the fleet sent one (seconds or an
                                 HTTP date, capped at ``max_delay_s``), else
                                 full-jitter exponential backoff, a uniform
                                 random delay in [0, min(max_delay_s,
                                 base_delay_s * 2^attempt)]
401                              the token is refused: nothing is quarantined,
                                 the run stops with :class:`onboard.errors.ConfigError`
==============================  ==============================================

A log whose retries run out stays in the spool and the run stops there
(the fleet is unreachable; the next run starts again with it). A spooled
file that is not a valid classified log is quarantined without being sent.
Posting is idempotent on the fleet's side (``log_id``), so a log sent again
after a lost answer is answered 200 and nothing is counted twice.

Bodies go gzip-compressed (``Content-Encoding: gzip``): a one-hour log is
about 400 kB of JSON and 40 kB gzipped, which matters on a mobile link.
The token goes with every post, so the uploader refuses a plain ``http://``
fleet other than this machine (``localhost``, 127.0.0.0/8, ``::1``) unless
told ``insecure_http`` (``--insecure-http``): use https.

Imports the standard library, httpx and :mod:`onboard` modules below it.
"""

from __future__ import annotations

import email.utils
import gzip
import ipaddress
import logging
import random
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import httpx

from onboard.errors import ConfigError, SchemaError
from onboard.spool import Spool

__all__ = ["BackgroundUploader", "UploadPolicy", "UploadReport", "Uploader", "check_fleet_url",
           "is_loopback_host", "read_token_file", "retry_after_s"]

_log = logging.getLogger("onboard.uploader")
_RETRY_STATUS = frozenset({408, 429, 500, 502, 503, 504})


@dataclass(frozen=True)
class UploadPolicy:
    """Retry settings (times in s): ``max_attempts`` posts per log per run."""

    base_delay_s: float = 1.0
    max_delay_s: float = 300.0
    max_attempts: int = 8
    timeout_s: float = 60.0

    def __post_init__(self) -> None:
        if self.base_delay_s < 0 or self.max_delay_s < self.base_delay_s:
            raise ConfigError("need 0 <= base_delay_s <= max_delay_s")
        if self.max_attempts < 1 or self.timeout_s <= 0:
            raise ConfigError("need max_attempts >= 1 and timeout_s > 0")


@dataclass(frozen=True)
class UploadReport:
    """What one run did: log ids uploaded (201), already stored (200),
    quarantined (with reasons), and the number left in the spool."""

    uploaded: tuple[str, ...] = ()
    already_stored: tuple[str, ...] = ()
    quarantined: tuple[tuple[str, str], ...] = ()
    left_in_spool: int = 0
    attempts: int = 0
    stopped_reason: str | None = None

    def lines(self) -> list[str]:
        """The report as ``onboard upload`` prints it: counts, each quarantined log with
        its reason, why the run stopped early."""
        out = [f"uploaded {len(self.uploaded)}, already stored {len(self.already_stored)}, "
               f"quarantined {len(self.quarantined)}, left in spool {self.left_in_spool}"]
        out += [f"  quarantined {log_id}: {reason}" for log_id, reason in self.quarantined]
        if self.stopped_reason:
            out.append(f"  stopped: {self.stopped_reason}")
        return out


@dataclass
class _Tally:
    uploaded: list[str] = field(default_factory=list)
    already: list[str] = field(default_factory=list)
    quarantined: list[tuple[str, str]] = field(default_factory=list)
    attempts: int = 0


def read_token_file(path: str | Path) -> str:
    """The token in a file (surrounding whitespace removed); :class:`ConfigError` if none."""
    p = Path(path)
    try:
        token = p.read_text(encoding="utf-8").strip()
    except OSError as exc:
        raise ConfigError(f"cannot read the token file {p}: {exc}") from None
    if not token or any(c.isspace() for c in token):
        raise ConfigError(f"{p} does not hold one token; write the output of 'motoprofile "
                          "fleet token create --scope vehicle --vehicle ID' into it")
    return token


def is_loopback_host(host: str) -> bool:
    """Whether ``host`` (from a URL) names this machine: ``localhost`` (RFC 6761, also
    ``*.localhost``) or an address in 127.0.0.0/8 or ``::1``. Names are not looked up:
    a name that resolves to 127.0.0.1 today may not tomorrow."""
    name = host.strip("[]").rstrip(".").lower()
    if name == "localhost" or name.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def check_fleet_url(fleet_url: str, insecure_http: bool = False) -> None:
    """:class:`ConfigError` unless ``fleet_url`` is https, or http to this machine, or
    http anywhere with ``insecure_http``: over plain http the vehicle token (and the
    rides) cross the network readable by anyone on the way."""
    try:
        url = httpx.URL(fleet_url)
    except (httpx.InvalidURL, TypeError):
        url = None
    if url is None or url.scheme not in ("http", "https") or not url.host:
        raise ConfigError(f"--fleet {fleet_url!r} must be an http:// or https:// URL")
    if url.scheme == "http" and not insecure_http and not is_loopback_host(url.host):
        raise ConfigError(
            f"--fleet {fleet_url} is plain http to another machine: the token would cross "
            "the network unencrypted; use https:// (TLS in front of the fleet service) or, "
            "on a network you trust, --insecure-http")


def retry_after_s(value: str | None, now: datetime | None = None) -> float | None:
    """Seconds to wait from a ``Retry-After`` header (delta-seconds or HTTP date), or None."""
    if not value:
        return None
    text = value.strip()
    if text.isdigit():
        return float(text)
    try:
        when = email.utils.parsedate_to_datetime(text)
    except (TypeError, ValueError):
        return None
    if when.tzinfo is None:
        when = when.replace(tzinfo=UTC)
    return max(0.0, (when - (now or datetime.now(UTC))).total_seconds())


class Uploader:
    """Posts spooled logs to one fleet service.

    The token goes in every request, so a plain ``http://`` fleet URL is refused
    unless it names this machine (see :func:`check_fleet_url`) or ``insecure_http``
    says the network is trusted. ``transport`` (an httpx transport) and
    ``sleep``/``rng`` are for tests; by default real HTTP, ``time.sleep`` and a
    system-seeded RNG.
    """

    def __init__(self, fleet_url: str, token: str, policy: UploadPolicy | None = None, *,
                 insecure_http: bool = False,
                 transport: httpx.BaseTransport | None = None,
                 sleep: Callable[[float], None] = time.sleep,
                 rng: random.Random | None = None) -> None:
        check_fleet_url(fleet_url, insecure_http)
        self.url = fleet_url.rstrip("/") + "/v1/logs"
        self.policy = policy or UploadPolicy()
        self._sleep = sleep
        self._rng = rng or random.Random()
        self._client = httpx.Client(transport=transport, timeout=self.policy.timeout_s,
                                    headers={"Authorization": f"Bearer {token}",
                                             "Content-Type": "application/json",
                                             "Content-Encoding": "gzip"})

    def close(self) -> None:
        self._client.close()

    def __enter__(self) -> Uploader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def backoff_s(self, attempt: int) -> float:
        """Full-jitter delay before retry ``attempt`` (0-based)."""
        cap = min(self.policy.max_delay_s, self.policy.base_delay_s * 2.0 ** attempt)
        return self._rng.uniform(0.0, cap)

    def upload_spool(self, spool: Spool) -> UploadReport:
        """Upload every pending log (see the module docstring for what each answer does)."""
        tally = _Tally()
        stopped: str | None = None
        for path in list(spool.pending()):
            stopped = self._upload_one(spool, path, tally)
            if stopped:
                break
        left = sum(1 for _ in spool.pending())
        return UploadReport(tuple(tally.uploaded), tuple(tally.already),
                            tuple(tally.quarantined), left, tally.attempts, stopped)

    def _quarantine(self, spool: Spool, path: Path, reason: str, tally: _Tally) -> None:
        spool.quarantine(path, reason)
        tally.quarantined.append((path.stem, reason))
        _log.warning("quarantined %s: %s", path.name, reason)

    def _upload_one(self, spool: Spool, path: Path, tally: _Tally) -> str | None:
        try:
            log = spool.load(path)
            body = gzip.compress(path.read_bytes(), compresslevel=6, mtime=0)
        except FileNotFoundError:
            return None  # taken by another uploader meanwhile
        except SchemaError as exc:
            self._quarantine(spool, path, f"not a valid classified log: {exc}", tally)
            return None
        last = ""
        for attempt in range(self.policy.max_attempts):
            tally.attempts += 1
            try:
                r = self._client.post(self.url, content=body)
            except httpx.TransportError as exc:
                last, delay = f"{type(exc).__name__}: {exc}", None
            else:
                if r.status_code in (200, 201):
                    spool.remove(path)
                    (tally.uploaded if r.status_code == 201 else tally.already).append(
                        log.log_id)
                    return None
                if r.status_code == 401:
                    raise ConfigError(f"the fleet refused the token (HTTP 401: "
                                      f"{_message(r)}); check --token-file")
                if r.status_code not in _RETRY_STATUS:
                    self._quarantine(spool, path, f"HTTP {r.status_code}: {_message(r)}", tally)
                    return None
                last = f"HTTP {r.status_code}: {_message(r)}"
                delay = retry_after_s(r.headers.get("Retry-After"))
            if attempt + 1 < self.policy.max_attempts:
                wait = self.backoff_s(attempt) if delay is None else min(
                    delay, self.policy.max_delay_s)
                _log.info("%s: %s; retrying in %.1f s", path.name, last, wait)
                self._sleep(wait)
        return (f"{path.name}: no answer after {self.policy.max_attempts} attempts ({last}); "
                "it stays in the spool for the next run")


def _message(r: httpx.Response) -> str:
    try:
        doc = r.json()
    except ValueError:
        return r.text[:500] or r.reason_phrase
    if isinstance(doc, dict):
        msg = str(doc.get("message") or doc.get("detail") or doc)
        problems = doc.get("problems")
        if isinstance(problems, list) and problems:
            msg += " (" + "; ".join(str(p) for p in problems[:10]) + ")"
        return msg[:2000]
    return str(doc)[:500]


class _Stopping(Exception):
    """Raised inside a retry wait when the background uploader is told to stop now."""


class BackgroundUploader:
    """Sends the spool to the fleet from a daemon thread while the live loop rides on.

    Every ``poll_s`` (and at once after :meth:`wake`) it runs
    :meth:`Uploader.upload_spool`, with the same answers and retries; a retry
    wait never holds up the ride. :meth:`stop` makes one last pass of at most
    ``grace_s`` and leaves whatever is not sent in the spool for the next
    run. A refused token (401) stops the uploading, not the ride: the reason
    is in :attr:`error` and goes to ``notice``.
    """

    def __init__(self, spool: Spool, fleet_url: str, token: str,
                 policy: UploadPolicy | None = None, *, poll_s: float = 5.0,
                 notice: Callable[[str], None] | None = None, insecure_http: bool = False,
                 transport: httpx.BaseTransport | None = None) -> None:
        if poll_s <= 0:
            raise ConfigError("the upload poll interval must be positive")
        self.spool = spool
        self.poll_s = poll_s
        self._notice = notice or (lambda msg: _log.warning("%s", msg))
        self._wake = threading.Event()
        self._final = threading.Event()
        self._abort = threading.Event()
        self._uploader = Uploader(fleet_url, token, policy, insecure_http=insecure_http,
                                  transport=transport, sleep=self._sleep)
        self._thread = threading.Thread(target=self._run, name="uploader", daemon=True)
        self._last_stop_reason: str | None = None
        self.uploaded: list[str] = []
        self.already_stored: list[str] = []
        self.quarantined: list[tuple[str, str]] = []
        self.error: str | None = None

    def start(self) -> BackgroundUploader:
        self._thread.start()
        return self

    def wake(self) -> None:
        """Upload now (e.g. a ride was just spooled) instead of at the next poll."""
        self._wake.set()

    def _sleep(self, seconds: float) -> None:
        if self._abort.wait(seconds):
            raise _Stopping

    def _run(self) -> None:
        try:
            while True:
                self._wake.clear()
                last_pass = self._final.is_set()  # a pass begun after stop() sees every log
                try:
                    report = self._uploader.upload_spool(self.spool)
                except _Stopping:
                    return
                except ConfigError as exc:
                    self.error = str(exc)
                    self._notice(f"upload stopped: {exc}")
                    return
                except OSError as exc:  # the spool directory itself is unusable
                    self.error = f"cannot read the spool {self.spool.directory}: {exc}"
                    self._notice(f"upload stopped: {self.error}")
                    return
                self.uploaded += report.uploaded
                self.already_stored += report.already_stored
                self.quarantined += report.quarantined
                for log_id, reason in report.quarantined:
                    self._notice(f"log {log_id} quarantined: {reason}")
                if report.uploaded:
                    self._notice(f"uploaded {len(report.uploaded)} log(s) to the fleet")
                if report.stopped_reason and report.stopped_reason != self._last_stop_reason:
                    self._notice(f"upload paused: {report.stopped_reason}")
                self._last_stop_reason = report.stopped_reason
                if last_pass:
                    return
                self._wake.wait(self.poll_s)
        finally:
            self._uploader.close()

    def stop(self, grace_s: float = 10.0) -> int:
        """One last pass of at most ``grace_s``, then stop; the logs left in the spool."""
        self._final.set()
        self._wake.set()
        if self._thread.is_alive():
            self._thread.join(grace_s)
        if self._thread.is_alive():
            self._abort.set()  # ends a retry wait; a post in flight ends by its timeout
            self._thread.join(self._uploader.policy.timeout_s + 1.0)
        return sum(1 for _ in self.spool.pending())
