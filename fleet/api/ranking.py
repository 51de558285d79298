"""``GET /v1/ranking``: customers by total damage score, the design-relevant one."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from fleet.api._responses import errors, finite_or_none
from fleet.api.deps import DatabaseDep, ReaderDep
from fleet.api.schemas import RankingPublic
from fleet.services.ranking import Ranked, Ranking, loads_of_kind, rank_customers

__all__ = ["ranking_json", "router"]

router = APIRouter(prefix="/v1", tags=["ranking"])

DESCRIPTION = """\
For each `load` (repeat the parameter for several), the total damage score of
every customer, d_tot(k) = sum_ij n_ij(k) d_ij (thesis Eq. 4.2 for vertical,
Eq. 5.6 for lateral matrices, the same product with a longitudinal one), with
the newest matrix of the load's `statistic`
series (`median` by default; `min` and `max` are the other statistics of the
per-second damages in a cell, thesis Table 4.7). Every ranking says which
`statistic` and `matrix_version` it used. Seconds in
cells where the matrix is null (special/misuse region) are reported as
`uncovered_seconds`, never counted as zero damage silently.

Rank 1 is the most damaging customer; equal scores rank by vehicle_id. The
design-relevant customer at `percentile` P is chosen by the **nearest-rank**
rule: sort the N customers by ascending score and take the one at ordinal
n = ceil(P/100 * N); its rank is N - n + 1. `per_1000_km=true` divides each
score by the customer's distance in units of 1,000 km. `limit` shortens the
`customers` list (the percentile is always taken over all customers).

`kind` (vertical, lateral or longitudinal) adds every load with a stored
matrix of that kind, e.g. `?kind=lateral` ranks by fy_front_n, fy_rear_n and
the vertical loads in the curve. The top-level fields are those of the first
load (docs/architecture.md §5.2 shape); `rankings` has one entry per requested load, in the
order asked. A longitudinal ranking also counts, as uncovered seconds, the
riding of logs written before motoprofile measured longitudinal
acceleration.

A score or distance that is not a finite number (possible only with data an
earlier version stored without bounds) is `null` for that customer, with a
`problem` saying so, and ranks above every finite score; the answer never
fails for all because of one customer.
"""


def _customer_json(c: Ranked) -> dict[str, Any]:
    doc: dict[str, Any] = {"vehicle_id": c.vehicle_id,
                           "damage_score": finite_or_none(c.damage_score), "rank": c.rank,
                           "uncovered_seconds": c.uncovered_seconds,
                           "distance_m": finite_or_none(c.distance_m)}
    bad = [what for what, x in (("damage score", c.damage_score),
                                ("distance", c.distance_m)) if not math.isfinite(x)]
    if bad:
        doc["problem"] = (f"the {' and the '.join(bad)} of this customer is not a finite "
                          f"number ({c.damage_score!r}, {c.distance_m!r} m): data stored by an "
                          "earlier version without bounds; erase the offending log or "
                          "matrix")
    return doc


def ranking_json(r: Ranking) -> dict[str, Any]:
    """The JSON of one ranking; a value that is not a finite number is null and the
    customer's ``problem`` says so (JSON has no infinity, and one customer must not make
    the answer fail for all)."""
    return {
        "load": r.load, "kind": r.kind, "matrix_version": r.matrix_version,
        "statistic": r.statistic, "percentile": r.percentile, "per_1000_km": r.per_1000_km,
        "customer_count": r.customer_count, "uncovered_seconds": r.uncovered_seconds,
        "customers": [_customer_json(c) for c in r.customers],
        "design_relevant": None if r.design_relevant is None else {
            "vehicle_id": r.design_relevant.vehicle_id,
            "damage_score": finite_or_none(r.design_relevant.damage_score),
            "rank": r.design_relevant.rank},
    }


@router.get("/ranking", response_model=RankingPublic, summary="Rank customers by damage score",
            description=DESCRIPTION, responses=errors(403, 404, 422))
async def ranking(
    _: ReaderDep, db: DatabaseDep,
    load: Annotated[list[str] | None, Query(max_length=32,
                                            description="load name(s); repeat for several")
                    ] = None,
    kind: Annotated[Literal["vertical", "lateral", "longitudinal"] | None,
                    Query(description="rank every load with a stored matrix of this kind "
                                      "(after the loads named by `load`)")] = None,
    percentile: Annotated[float, Query(gt=0, le=100)] = 95.0,
    statistic: Annotated[Literal["median", "min", "max"],
                         Query(description="which matrix series of each load ranks")] = "median",
    per_1000_km: bool = False,
    limit: Annotated[int | None, Query(ge=1, le=10**9)] = None,
) -> JSONResponse:
    results = await run_in_threadpool(_rank, db, load or [], kind, percentile, statistic,
                                      per_1000_km, limit)
    docs = [ranking_json(r) for r in results]
    return JSONResponse({**docs[0], "rankings": docs})


def _rank(db: Any, load: list[str], kind: str | None, percentile: float, statistic: str,
          per_1000_km: bool, limit: int | None) -> list[Ranking]:
    loads = [*load, *(loads_of_kind(db, kind, statistic) if kind else [])]
    return rank_customers(db, list(dict.fromkeys(loads)), percentile, statistic=statistic,
                          per_1000_km=per_1000_km, limit=limit)
