"""HTTP client for the fleet service: a customer's profile and the design-relevant customer.

Talks to the fleet API of docs/architecture.md §5.2 over HTTP only (never its database):

- ``GET /v1/customers/{vehicle_id}/profile`` returns a
  ``motoprofile.customer-profile/1`` document (read with
  :func:`onboard.customer_profile.from_json_dict`);
- ``GET /v1/ranking?load=L&percentile=P`` returns the ranking, whose
  ``design_relevant.vehicle_id`` names the customer at that percentile.

Every request carries ``Authorization: Bearer <token>``; the token comes
from a file (``--token-file``) or the environment variable
``MOTOPROFILE_TOKEN`` (:func:`read_token`). Failures raise
:class:`replay.errors.FleetRequestError` with the status and what to do.

Imports httpx, the standard library, :mod:`onboard.customer_profile` and
:mod:`replay.errors`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from urllib.parse import quote

import httpx

from onboard.customer_profile import CustomerProfile, from_json_dict
from replay.errors import FleetRequestError

__all__ = ["TOKEN_ENV", "design_relevant_customer", "fetch_profile", "parse_load_at",
           "read_token"]

#: Environment variable holding the bearer token.
TOKEN_ENV = "MOTOPROFILE_TOKEN"
_TIMEOUT_S = 60.0


def read_token(token_file: str | os.PathLike[str] | None = None,
               env: Mapping[str, str] | None = None) -> str | None:
    """The bearer token: ``token_file``'s first line, else ``$MOTOPROFILE_TOKEN``, else None."""
    if token_file is not None:
        try:
            text = Path(token_file).read_text(encoding="utf-8").strip()
        except OSError as exc:
            raise FleetRequestError(f"cannot read token file {os.fspath(token_file)!r}: "
                                    f"{exc.strerror}") from None
        if not text:
            raise FleetRequestError(f"token file {os.fspath(token_file)!r} is empty")
        return text.splitlines()[0].strip()
    env = os.environ if env is None else env
    return env.get(TOKEN_ENV) or None


def parse_load_at(text: str) -> tuple[str, float]:
    """``"fz_front_n@95"`` -> ``("fz_front_n", 95.0)`` (percentile in 0..100)."""
    load, sep, pct = text.rpartition("@")
    try:
        value = float(pct)
    except ValueError:
        value = math.nan
    if not sep or not load or not (math.isfinite(value) and 0 <= value <= 100):
        raise FleetRequestError(f"--design-relevant {text!r} must be LOAD@PERCENTILE, e.g. "
                                "fz_front_n@95, with a percentile from 0 to 100")
    return load, value


def _client(base_url: str, token: str | None, client: httpx.Client | None,
            insecure_http: bool = False) -> httpx.Client:
    if client is not None:
        if token:
            client.headers["Authorization"] = f"Bearer {token}"
        return client
    if not base_url.startswith(("http://", "https://")):
        raise FleetRequestError(f"fleet URL {base_url!r} must start with http:// or https://")
    if token:
        # the uploader's rule: an analyst token over plain http only to this machine
        from onboard.errors import ConfigError
        from onboard.uploader import check_fleet_url

        try:
            check_fleet_url(base_url, insecure_http)
        except ConfigError as exc:
            raise FleetRequestError(str(exc)) from None
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    return httpx.Client(base_url=base_url, headers=headers, timeout=_TIMEOUT_S)


def _get(client: httpx.Client, url: str, what: str) -> Any:
    try:
        response = client.get(url)
    except httpx.HTTPError as exc:
        raise FleetRequestError(f"cannot reach the fleet service for {what}: {exc}; check --fleet "
                                "and that the service runs") from None
    if response.status_code in (401, 403):
        raise FleetRequestError(f"the fleet service refused {what} ({response.status_code}): "
                                f"give an analyst token with --token-file or ${TOKEN_ENV}")
    if response.status_code == 404:
        raise FleetRequestError(f"the fleet service has no {what} (404)")
    if response.status_code != 200:
        raise FleetRequestError(f"the fleet service answered {response.status_code} for {what}: "
                                f"{response.text[:200]}")
    try:
        return response.json()
    except ValueError:
        raise FleetRequestError(f"the fleet service sent no JSON for {what}") from None


def fetch_profile(base_url: str, vehicle_id: str, token: str | None = None, *,
                  client: httpx.Client | None = None,
                  insecure_http: bool = False) -> CustomerProfile:
    """``GET /v1/customers/{vehicle_id}/profile`` as a :class:`CustomerProfile`.

    ``client``: an ``httpx.Client`` to use instead of a new one (tests pass a
    FastAPI ``TestClient``); its base URL is then used. A token goes over plain
    http only to this machine unless ``insecure_http``
    (:func:`onboard.uploader.check_fleet_url`).
    """
    c = _client(base_url, token, client, insecure_http)
    try:
        doc = _get(c, f"/v1/customers/{quote(vehicle_id, safe='')}/profile",
                   f"customer {vehicle_id!r}")
    finally:
        if client is None:
            c.close()
    return from_json_dict(doc)


def design_relevant_customer(base_url: str, load: str, percentile: float,
                             token: str | None = None, *,
                             client: httpx.Client | None = None,
                             insecure_http: bool = False) -> str:
    """The ``vehicle_id`` of the design-relevant customer for ``load`` at ``percentile``."""
    c = _client(base_url, token, client, insecure_http)
    try:
        doc = _get(c, "/v1/ranking?" + str(httpx.QueryParams(load=load, percentile=percentile)),
                   f"ranking for {load} at {percentile:g} %")
    finally:
        if client is None:
            c.close()
    chosen = doc.get("design_relevant") if isinstance(doc, dict) else None
    vid = chosen.get("vehicle_id") if isinstance(chosen, dict) else None
    if not isinstance(vid, str) or not vid:
        raise FleetRequestError(f"the ranking for {load} at {percentile:g} % names no "
                                "design-relevant customer (no customers, or no damage matrix "
                                "for that load)")
    return vid
