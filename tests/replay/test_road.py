"""Tests of replay.road: a track's road settings and its streamed generator (thesis 4.2.3).

The generator's own functions (lines, sums, class layout) are tested in
tests/onboard/simulation/test_road.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from onboard.errors import ConfigError
from onboard.iso8608 import CLASSES, gd_n0_m3
from onboard.profile import classify_profile
from onboard.simulation.road import fft_road_m, fft_spectrum, log_amplitude, sine_sum_grid_m
from onboard.testing import octave_deviation_log10
from replay.road import (
    ClassLayout,
    RoadGenerator,
    RoadSettings,
    lateral_grid_m,
    lateral_positions_m,
)


def _octave_check(z: np.ndarray, ds: float, gd0: float, band: tuple[float, float]) -> np.ndarray:
    """log10(smoothed Welch PSD / G_d) at the octave centres inside the band (at least 6)."""
    return octave_deviation_log10(z, ds, gd0, band, min_bands=6)


@pytest.mark.parametrize("method", ["sines", "fft"])
def test_welch_psd_within_a_tenth_of_a_decade_of_gd(method: str) -> None:
    # Acceptance (issue 6): the Welch PSD lies within 0.1 decade of G_d at the
    # octave centres. 40 km of class C at 5 cm, both generators, same PSD.
    cfg = RoadSettings(method=method)
    gen = RoadGenerator(ClassLayout.uniform("C", 40_000.0), cfg, seed=3)
    dev = _octave_check(gen.elevation_m(), cfg.ds_m, gd_n0_m3("C"), (0.011, 2.83))
    assert np.max(np.abs(dev)) < 0.1


def test_thesis_amplitude_gives_half_the_psd() -> None:
    cfg = RoadSettings(amplitude="thesis")
    gen = RoadGenerator(ClassLayout.uniform("C", 40_000.0), cfg, seed=3)
    dev = _octave_check(gen.elevation_m(), cfg.ds_m, gd_n0_m3("C"), (0.011, 2.83))
    # log10(1/2) = -0.301: the lower boundary of the class (docs/architecture.md §3.3).
    np.testing.assert_allclose(dev, np.log10(0.5), atol=0.1)


# Round trip through onboard's profile classifier on 15 m windows. With the
# thesis' band (up to 2.83 cycles/m) it cannot hold: a 15 m window at 5 cm
# votes with the octave bands 0.5, 1, 2 and 4 cycles/m (onboard.profile's
# usable_bands: smoothing support n_c/2..2 n_c inside 3/15 m .. 0.8 x Nyquist =
# 0.2..8 cycles/m), and the 4 cycles/m band's support 2..8 cycles/m is almost
# empty above 2.83 (it reads 0.76 decade low, more than a class), the 2 cycles/m
# band's 0.03 decade low. Measured: 86-94 % correct for B-E at 5 cm and 96-99 %
# at 10 cm (bands 0.5-2 only, noisier). So the round trip generates the band the
# classifier reads, 0.011..8 cycles/m, and the goal (>= 99 %) is kept as is.
_ROUND_TRIP_BAND = (0.011, 8.0)


@pytest.mark.parametrize("method", ["sines", "fft"])
@pytest.mark.parametrize("cls", ["A", "B", "C", "D", "E"])
def test_round_trip_through_the_profile_classifier(cls: str, method: str) -> None:
    cfg = RoadSettings(method=method, n_min_cpm=_ROUND_TRIP_BAND[0],
                       n_max_cpm=_ROUND_TRIP_BAND[1])
    correct = total = 0
    # Four seeds of 3 km: the 1,000 equally spaced sines repeat their envelope
    # every 1/dn = 125 m here, so one seed alone has few independent windows.
    for seed in range(4):
        z = RoadGenerator(ClassLayout.uniform(cls, 3000.0), cfg, seed=seed).elevation_m()
        segs = [s for s in classify_profile(z, cfg.ds_m, 15.0).segments
                if s.length_m >= 15.0 - 1e-9]
        correct += sum(s.road_class == cls for s in segs)
        total += len(segs)
    # Acceptance (issue 6): >= 99 % of 15 m windows (measured: 99.8-100 %).
    assert correct / total >= 0.99


def test_whole_road_classified_as_its_class_with_the_thesis_band() -> None:
    # With 1024 m windows all ten bands vote; the thesis band still gives the class.
    for k, cls in enumerate(CLASSES[:5]):
        gen = RoadGenerator(ClassLayout.uniform(cls, 20_000.0), RoadSettings(), seed=k)
        assert classify_profile(gen.elevation_m(), 0.05).road_class == cls


def test_chunks_give_the_same_road_at_every_split_point() -> None:
    layout = ClassLayout(np.array([0.0, 3.0, 4.0, 9.0, 12.0]), np.array([1, 4, 0, 2]))
    for method in ("sines", "fft"):
        gen = RoadGenerator(layout, RoadSettings(method=method, blend_m=2.0), seed=5)
        whole = gen.elevation_m()
        for split in range(1, gen.n_points):
            parts = np.concatenate((gen.chunk(0, split), gen.chunk(split, gen.n_points)))
            np.testing.assert_allclose(parts, whole, rtol=0, atol=1e-12)


def test_class_changes_are_smooth_and_slope_is_bounded() -> None:
    blend = 5.0
    layout = ClassLayout(np.array([0.0, 500.0, 520.0, 1000.0]), np.array([0, 4, 1]))
    s = np.arange(0.0, 1000.0, 0.01)
    a = log_amplitude(layout, s, blend)
    # Away from the changes, exactly the class's level.
    for k, (lo, hi) in enumerate(((0, 497.5), (502.5, 517.5), (522.5, 1000))):
        sel = (s < hi) & (s > lo)
        np.testing.assert_allclose(a[sel], 0.5 * np.log(gd_n0_m3(int(layout.class_index[k]))))
    # No step: a changes by at most (max slope) x ds between samples, the max
    # slope being 2 |D| / blend with D = ln sqrt(G_E / G_A) = 4 ln 2.
    bound = 2 * 4 * np.log(2.0) / blend
    assert np.max(np.abs(np.diff(a))) <= bound * 0.01 * (1 + 1e-9)
    gen = RoadGenerator(layout, RoadSettings(ds_m=0.01, blend_m=blend), seed=1)
    z = gen.elevation_m()
    unit = gen.unit_chunk(0, gen.n_points)
    slope = np.diff(z) / 0.01
    scale = np.exp(log_amplitude(layout, np.arange(gen.n_points) * 0.01, blend))
    limit = scale[:-1] * (np.abs(np.diff(unit)) / 0.01 + np.abs(unit[:-1]) * bound)
    # Module docstring: |dz/ds| <= exp(a) (|du/ds| + |u| 2 sum|D| / blend), to the
    # first order of the 1 cm step.
    assert np.all(np.abs(slope) <= limit * 1.01 + 1e-9)


def test_settings_are_checked() -> None:
    with pytest.raises(ConfigError, match="Nyquist"):
        RoadSettings(n_max_cpm=12.0, ds_m=0.05)
    with pytest.raises(ConfigError, match="one of"):
        RoadSettings(method="wavelets")
    with pytest.raises(ConfigError, match="amplitude"):
        RoadSettings(amplitude="two-sided")
    with pytest.raises(ConfigError, match="0 < n_min < n_max"):
        RoadSettings(n_min_cpm=2.0, n_max_cpm=1.0)
    with pytest.raises(ConfigError, match="equally spaced"):
        sine_sum_grid_m(fft_spectrum(100, 0.1, n_min_cpm=0.5, n_max_cpm=1.0).__class__(
            np.array([0.1, 0.2, 0.4]), np.ones(3), np.zeros(3)), 0.0, 0.1, 10)


def test_lateral_grid_is_the_same_profile_across() -> None:
    v = lateral_positions_m(3.0, 3)
    np.testing.assert_allclose(v, [-1.5, 0.0, 1.5])
    grid = lateral_grid_m(np.arange(4.0), v)
    assert grid.shape == (4, 3)
    np.testing.assert_array_equal(grid[:, 0], grid[:, 2])
    with pytest.raises(ConfigError):
        lateral_positions_m(3.0, 1)


# Replay's roads before the generator moved to onboard.simulation.road
# (computed at commit f19ad9c, numpy 2 on x86-64): nine samples spread over
# the road and the rms. The damage-matrix cache of replay.loads is keyed by
# the inputs, not by the road, so these must not change. Tolerance: 1e-12 of
# the rms, rounding only (another draw or phase convention changes every sample).
_LAYOUT = ((0.0, 300.0, 310.0, 900.0), (2, 4, 3))
_REFERENCE = {
    "sines": ([-0.003981040875664886, 0.019365819089180787, 0.014412947348228853,
               0.012437849444478307, -0.01897768324420446, -0.039695227022285846,
               0.024763945201979953, -0.03612669772785288, -0.010295985869580769],
              0.0295127519955754),
    "fft": ([0.004571561397135384, -0.014960091066598923, 0.018729087770652044,
             0.0011813155406498385, 0.01305884916650766, -0.014866524187292115,
             0.033159583556136026, -0.023214443440052378, 0.007354014942555218],
            0.026200138806822208),
    # fft_road_m(12345, 0.05, 2.0, seed=2): the unit roads of replay.loads.matrix.
    "fft_road_m": ([0.021753420339364022, -2.4441460412042515, -1.320414983324578,
                    1.649820011100303, 2.4566758963589046, 0.06591896507436411,
                    2.627983121040356, -0.22159471153326699, 1.8063292952879206],
                   1.3824387396713882),
}


@pytest.mark.parametrize("case", sorted(_REFERENCE))
def test_replay_roads_are_unchanged_for_a_seed(case: str) -> None:
    if case == "fft_road_m":
        z = fft_road_m(12345, 0.05, 2.0, seed=2)
    else:
        layout = ClassLayout(np.array(_LAYOUT[0]), np.array(_LAYOUT[1]))
        z = RoadGenerator(layout, RoadSettings(method=case), seed=5).elevation_m()
    samples, rms = _REFERENCE[case]
    idx = np.linspace(0, z.size - 1, 9).astype(int)
    np.testing.assert_allclose(z[idx], samples, rtol=0, atol=1e-12 * rms)
    assert float(np.sqrt(np.mean(z**2))) == pytest.approx(rms, rel=1e-12)
