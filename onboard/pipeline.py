"""From uniform signals to a classified log: classifier, curves and histograms together.

:class:`RideClassifier` is the onboard processing chain after decoding and
resampling: it takes :class:`onboard.signals.UniformSignals` in chunks (from a
CSV, a CAN log or a live bus), runs the roughness classifier, the curve
detector and the longitudinal estimator (the acceleration of every second
from the speed signal, :mod:`onboard.longitudinal`) side by side, joins
their per-second output into :class:`onboard.classified_log.SecondRecord`,
and at :meth:`finish` builds the classified log with its three histograms.
Like its parts it is streaming: any chunking gives the same log.

Each whole second ``k`` of the stream (samples ``[k fs, (k+1) fs)``) becomes
one record once the roughness classifier (which waits for the end of its
analysis window), the curve detector (which waits until a curve is
confirmed) and the longitudinal estimator (which waits for the second's
last sample) have released it. The trailing part of a second at the end of a
ride is counted in the log's duration and distance but gets no record.

Imports :mod:`onboard` modules only.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from datetime import datetime

import numpy as np

from onboard import __version__
from onboard.classified_log import (
    ClassifiedLog,
    SecondRecord,
    VehicleModelRef,
    histograms_from_records,
    make_log_id,
    vehicle_id_problem,
)
from onboard.curves import Curve, CurveChunk, CurveDetector, CurveDetectorConfig
from onboard.errors import ConfigError
from onboard.iso8608 import CLASSES
from onboard.longitudinal import AccelChunk, LongitudinalEstimator
from onboard.roughness import RoughnessClassifier, RoughnessConfig, SecondResults
from onboard.signals import UniformSignals
from onboard.vehicle import Vehicle

__all__ = ["RideClassifier", "RideSettings", "classify_signals", "classify_stream",
           "curve_config_for"]


def curve_config_for(vehicle: Vehicle) -> CurveDetectorConfig:
    """Curve-detector defaults with the vehicle's tyre-width correction parameters."""
    return CurveDetectorConfig(tyre_crown_radius_m=vehicle.tyre_crown_radius_m,
                               cog_height_m=vehicle.cog_height_m)


@dataclass(frozen=True)
class RideSettings:
    """Settings of the whole chain; ``curves=None`` takes :func:`curve_config_for`."""

    roughness: RoughnessConfig = field(default_factory=RoughnessConfig)
    curves: CurveDetectorConfig | None = None

    def to_dict(self, vehicle: Vehicle) -> dict[str, object]:
        """Plain dict for the classified log's ``classifier`` entry."""
        cur = self.curves or curve_config_for(vehicle)
        return {
            "method": "thesis Appendix B: travel PSD / |H|^2, octave bands, Eq. 3.15",
            "roughness": self.roughness.to_dict(),
            "curves": {k: float(getattr(cur, k)) for k in cur.__dataclass_fields__},
        }


class RideClassifier:
    """Streaming chain: push uniform signal chunks, :meth:`finish` gives the log.

    Parameters
    ----------
    vehicle:
        Model whose transfer functions invert the suspension travel.
    fs_hz:
        Sample rate of the chunks (whole samples per second).
    vehicle_id:
        Pseudonymous id of the motorcycle, stored in the log; checked with the
        fleet's rule (:func:`onboard.classified_log.vehicle_id_problem`), so a
        log the fleet would refuse is never made.
    start_time:
        Timezone-aware time of the first sample.
    source_digest:
        Digest of the source (e.g. sha256 of the input file) for the log id.
    """

    def __init__(self, vehicle: Vehicle, fs_hz: float, *, vehicle_id: str,
                 start_time: datetime, source_digest: str,
                 settings: RideSettings | None = None) -> None:
        if start_time.tzinfo is None:
            raise ConfigError("start_time must be timezone-aware (UTC)")
        if why := vehicle_id_problem(vehicle_id):
            raise ConfigError(f"vehicle id {vehicle_id!r}: {why}")
        self.vehicle = vehicle
        self.settings = settings or RideSettings()
        self.fs_hz = float(fs_hz)
        self._per = round(fs_hz)
        self._rough = RoughnessClassifier(vehicle, fs_hz, self.settings.roughness)
        self._curves = CurveDetector(fs_hz, 0.0, self.settings.curves or curve_config_for(vehicle))
        self._longitudinal = LongitudinalEstimator(fs_hz)
        self._accel: dict[int, float] = {}
        self._accel_done = 0
        self._vehicle_id = vehicle_id
        self._start_time = start_time
        self._digest = source_digest
        self._rough_out: list[SecondResults] = []
        self._rough_done = 0
        self._curv: dict[int, float] = {}
        self._curv_done = 0
        self._curve_list: list[Curve] = []
        self._records: list[SecondRecord] = []
        self._rejected: dict[str, int] = {}
        self._n_samples = 0
        self._tail_speed_sum = 0.0
        self._speed_tail: np.ndarray = np.zeros(0)
        self._finished = False

    @property
    def records(self) -> tuple[SecondRecord, ...]:
        """Per-second records released so far."""
        return tuple(self._records)

    def push(self, chunk: UniformSignals) -> list[SecondRecord]:
        """Process a chunk; returns the per-second records it completed."""
        if self._finished:
            raise ConfigError("push() after finish(): start a new RideClassifier")
        if chunk.n_samples and abs(chunk.fs_hz - self.fs_hz) > 1e-9:
            raise ConfigError(f"chunk sampled at {chunk.fs_hz} Hz, classifier at {self.fs_hz} Hz")
        for key, n in chunk.rejections.items():
            self._rejected[key] = self._rejected.get(key, 0) + int(n)
        self._n_samples += chunk.n_samples
        self._track_tail(chunk.speed_mps)
        self._take(self._rough.push(chunk.speed_mps, chunk.susp_front_m, chunk.susp_rear_m),
                   self._curves.push(chunk.speed_mps, chunk.lean_rad),
                   self._longitudinal.push(chunk.speed_mps))
        return self._join()

    def finish(self) -> ClassifiedLog:
        """Flush both detectors and build the classified log."""
        if not self._finished:
            self._finished = True
            self._take(self._rough.finish(), self._curves.finish(), self._longitudinal.finish())
            self._join()
        records = tuple(self._records)
        tail = self._n_samples - len(records) * self._per
        distance = float(sum(r.distance_m for r in records)) + (
            self._tail_speed_sum / self.fs_hz if tail > 0 else 0.0)
        return ClassifiedLog(
            log_id=make_log_id(self._vehicle_id, self._start_time, self._digest),
            vehicle_id=self._vehicle_id,
            start_time=self._start_time,
            duration_s=self._n_samples / self.fs_hz,
            distance_m=distance,
            vehicle_model=VehicleModelRef(name=self.vehicle.name,
                                          fingerprint=self.vehicle.fingerprint()),
            classifier=self.settings.to_dict(self.vehicle),
            seconds=records,
            curves=tuple(self._curve_list),
            histograms=histograms_from_records(records),
            rejected_frames=dict(sorted(self._rejected.items())),
            software=f"motoprofile {__version__}",
        )

    # -- internals ---------------------------------------------------------------
    def _track_tail(self, speed: np.ndarray) -> None:
        """Keep the samples after the last whole second, for the trailing distance."""
        tail = np.concatenate([self._speed_tail, np.asarray(speed, dtype=np.float64)])
        keep = tail.size % self._per if self._per else 0
        self._speed_tail = tail[tail.size - keep:] if keep else np.zeros(0)
        self._tail_speed_sum = float(np.nansum(self._speed_tail))

    def _take(self, rough: SecondResults, curves: CurveChunk, accel: AccelChunk) -> None:
        for k, a in zip(accel.second_index.tolist(), accel.accel_mps2.tolist(), strict=True):
            self._accel[int(k)] = a
            self._accel_done = max(self._accel_done, int(k) + 1)
        if len(rough):
            self._rough_out.append(rough)
            self._rough_done = int(rough.second[-1]) + 1
        self._curve_list.extend(curves.curves)
        for k, c in zip(curves.second_index.tolist(), curves.mean_abs_curvature_1pm.tolist(),
                        strict=True):
            self._curv[int(k)] = c
            self._curv_done = max(self._curv_done, int(k) + 1)

    def _join(self) -> list[SecondRecord]:
        ready = min(self._rough_done, self._curv_done, self._accel_done)
        start = len(self._records)
        if ready <= start:
            return []
        rough = SecondResults.concat(self._rough_out)
        self._rough_out = []
        out: list[SecondRecord] = []
        keep_from = None
        for i in range(len(rough)):
            k = int(rough.second[i])
            if k >= ready:
                keep_from = i if keep_from is None else keep_from
                continue
            ci = int(rough.class_index[i])
            speed = float(rough.speed_mps[i])
            curv = self._curv.pop(k, math.nan)
            accel = self._accel.pop(k, math.nan)
            out.append(SecondRecord(
                t_s=float(k),
                distance_m=float(rough.distance_m[i]),
                speed_mps=None if math.isnan(speed) else speed,
                road_class=CLASSES[ci] if ci >= 0 else None,
                reason=rough.reason[i],
                curvature_1pm=None if math.isnan(curv) else float(curv),
                # Rounded: a chunking's last-bit differences stay out of the log.
                gd_n0_m3=float(f"{rough.gd_n0_m3[i]:.4g}") if ci >= 0 else None,
                class_margin_dec=round(float(rough.margin_dec[i]), 3) if ci >= 0 else None,
                accel_lon_mps2=None if math.isnan(accel) else float(accel),
            ))
        if keep_from is not None:
            self._rough_out = [rough.take(slice(keep_from, None))]
        self._records.extend(out)
        return out


def classify_signals(signals: UniformSignals, vehicle: Vehicle, *, vehicle_id: str,
                     start_time: datetime, source_digest: str,
                     settings: RideSettings | None = None) -> ClassifiedLog:
    """Classify a whole ride at once (the same log as streaming it)."""
    return classify_stream([signals], vehicle, fs_hz=signals.fs_hz, vehicle_id=vehicle_id,
                           start_time=start_time, source_digest=source_digest,
                           settings=settings)


def classify_stream(chunks: Iterable[UniformSignals], vehicle: Vehicle, *, fs_hz: float,
                    vehicle_id: str, start_time: datetime, source_digest: str,
                    settings: RideSettings | None = None) -> ClassifiedLog:
    """Classify a ride given as consecutive chunks sampled at ``fs_hz`` (Hz).

    Memory is bounded by the chunk size and the ride's records, not by the
    ride's samples (e.g. :meth:`onboard.decoded_csv.DecodedRide.chunks`).
    """
    chain = RideClassifier(vehicle, fs_hz, vehicle_id=vehicle_id, start_time=start_time,
                           source_digest=source_digest, settings=settings)
    for chunk in chunks:
        chain.push(chunk)
    return chain.finish()
