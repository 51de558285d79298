"""``/v1/customers``: totals, histograms and the profile replay reads; erasure (admin)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Query
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from fleet.api._responses import errors, finite_or_none
from fleet.api.deps import AdminDep, DatabaseDep, ReaderDep
from fleet.api.logs import erased_public
from fleet.api.schemas import (
    CustomerDetailPublic,
    CustomerListPublic,
    CustomerPublic,
    ErasedPublic,
    HistogramPublic,
    ProfilePublic,
)
from fleet.services.customers import (
    CustomerSummary,
    customer_detail,
    customer_profile,
    list_customers,
)
from fleet.services.erasure import delete_customer

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["customers"])

_NO_NUL = r"^[^\x00]*$"  # PostgreSQL text cannot hold NUL
VehiclePath = Annotated[str, Path(min_length=1, max_length=200, pattern=_NO_NUL,
                                  examples=["bike-0042"])]


def _public(c: CustomerSummary) -> CustomerPublic:
    # a total that is not finite (summed from logs an earlier version accepted) is null,
    # so that one customer cannot make the list of all fail
    return CustomerPublic(vehicle_id=c.vehicle_id, logs=c.logs, records=c.records,
                          duration_s=finite_or_none(c.duration_s),
                          distance_m=finite_or_none(c.distance_m),
                          first_start_time=c.first_start_time,
                          last_start_time=c.last_start_time)


@router.get("/customers", response_model=CustomerListPublic,
            summary="Customers (vehicles with logs) by vehicle_id, a page at a time",
            responses=errors(403, 422))
def list_all(_: ReaderDep, db: DatabaseDep,
             limit: Annotated[int, Query(ge=1, le=10000)] = 100,
             after: Annotated[str | None,
                              Query(max_length=200, pattern=_NO_NUL)] = None) -> CustomerListPublic:
    page = list_customers(db, limit, after)
    return CustomerListPublic(customers=[_public(c) for c in page],
                              next_after=page[-1].vehicle_id if len(page) == limit else None)


@router.get("/customers/{vehicle_id}", response_model=CustomerDetailPublic,
            summary="A customer's totals and summed histograms", responses=errors(403, 404))
def detail(vehicle_id: VehiclePath, _: ReaderDep, db: DatabaseDep) -> CustomerDetailPublic:
    summary, hist, unmeasured = customer_detail(db, vehicle_id)
    lon = hist.longitudinal
    return CustomerDetailPublic(
        **_public(summary).model_dump(),
        histograms={"vertical": HistogramPublic(**hist.vertical.to_json()),
                    "lateral": HistogramPublic(**hist.lateral.to_json()),
                    **({"longitudinal": HistogramPublic(**lon.to_json())} if lon else {})},
        unmeasured_longitudinal_s=unmeasured)


@router.get("/customers/{vehicle_id}/profile", response_model=ProfilePublic,
            summary="The customer's profile (motoprofile.customer-profile/1) for replay",
            responses=errors(403, 404))
async def profile(vehicle_id: VehiclePath, _: ReaderDep, db: DatabaseDep) -> JSONResponse:
    doc = await run_in_threadpool(customer_profile, db, vehicle_id)
    return JSONResponse(doc)


@router.delete(
    "/customers/{vehicle_id}", response_model=ErasedPublic,
    summary="Erase a customer: every log of the vehicle, its totals and its pseudonym (admin)",
    description=(
        "Removes every stored log of the vehicle and the customer (its vehicle_id is not "
        "kept); rankings of every worker leave it out at once. The vehicle's API tokens "
        "stay valid until revoked (DELETE /v1/tokens/{id}); a log it posts afterwards "
        "makes a new customer. 404 if the service has no such customer."),
    responses=errors(403, 404))
def erase(vehicle_id: VehiclePath, _: AdminDep, db: DatabaseDep) -> ErasedPublic:
    return erased_public(delete_customer(db, vehicle_id))
