"""Tests of replay.road: ISO 8608 roads by sine superposition (thesis Section 4.2.3)."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.errors import ConfigError
from onboard.iso8608 import BAND_CENTRES_CPM, CLASSES, gd_m3, gd_n0_m3, smooth_octave_bands
from onboard.profile import classify_profile, profile_psd
from replay.road import (
    ClassLayout,
    RoadGenerator,
    RoadSettings,
    fft_road_m,
    fft_spectrum,
    iso_sines,
    lateral_grid_m,
    lateral_positions_m,
    log_amplitude,
    sine_sum_grid_m,
    sine_sum_m,
    sorted_searchsorted,
)


def test_thesis_lines_and_one_sided_amplitude() -> None:
    # Thesis Eq. 4.6-4.8: 1,000 lines from 0.011 to 2.83 cycles/m.
    sp = iso_sines(gd_n0_m3("C"), seed=1)
    assert sp.n_cpm.size == 1000
    assert sp.n_cpm[0] == pytest.approx(0.011) and sp.n_cpm[-1] == pytest.approx(2.83)
    dn = (2.83 - 0.011) / 999
    # docs/architecture.md §3.3: A_i = sqrt(2 G_d(n_i) dn); the thesis' Eq. 4.5 has no 2.
    np.testing.assert_allclose(sp.amplitude_m**2, 2 * gd_m3(sp.n_cpm, 256e-6) * dn, rtol=1e-12)
    thesis = iso_sines(gd_n0_m3("C"), seed=1, amplitude="thesis")
    np.testing.assert_allclose(thesis.amplitude_m**2 * 2, sp.amplitude_m**2, rtol=1e-12)
    assert np.all((sp.phase_rad >= 0) & (sp.phase_rad < 2 * np.pi))
    # Seeds are reproducible and differ from each other.
    np.testing.assert_array_equal(iso_sines(seed=1).phase_rad, iso_sines(seed=1).phase_rad)
    assert not np.array_equal(iso_sines(seed=1).phase_rad, iso_sines(seed=2).phase_rad)


@pytest.mark.parametrize("start_m", [0.0, 12.345, 987654.3])
def test_chirp_z_evaluation_equals_the_plain_sum(start_m: float) -> None:
    sp = iso_sines(1.0, seed=4)
    n, ds = 3000, 0.05
    fast = sine_sum_grid_m(sp, start_m, ds, n, block=700)
    plain = sine_sum_m(sp, start_m + np.arange(n) * ds)
    # Exact to rounding: within 1e-10 of the sum of the amplitudes.
    np.testing.assert_allclose(fast, plain, rtol=0, atol=1e-10 * sp.amplitude_m.sum())


def test_fft_road_is_the_sum_of_its_lines() -> None:
    n, ds = 1001, 0.05
    z = fft_road_m(n, ds, 2.0, n_max_cpm=8.0, seed=2)
    spec = fft_spectrum(n, ds, 2.0, n_max_cpm=8.0, seed=2)
    plain = sine_sum_m(spec, np.arange(n) * ds)
    np.testing.assert_allclose(z, plain, rtol=0, atol=1e-12 * spec.amplitude_m.sum())
    # Lines n_i = i / L inside the band, amplitude sqrt(2 G_d dn) with dn = 1 / L,
    # L an even number of samples >= the road with small prime factors (1024 here).
    length = 1.0 / float(np.mean(np.diff(spec.n_cpm)))
    assert length == pytest.approx(1024 * ds)
    np.testing.assert_allclose(spec.n_cpm * length, np.rint(spec.n_cpm * length), atol=1e-9)
    np.testing.assert_allclose(spec.amplitude_m**2, 2 * gd_m3(spec.n_cpm, 2.0) / length,
                               rtol=1e-12)


def _octave_check(z: np.ndarray, ds: float, gd0: float, band: tuple[float, float]) -> np.ndarray:
    """log10(smoothed Welch PSD / G_d) at the octave centres whose smoothing support lies
    inside the generated band (the others see no or half their content)."""
    n, psd = profile_psd(z, ds)
    smoothed, _ = smooth_octave_bands(n[1:], psd[1:])
    inside = (BAND_CENTRES_CPM / 2 >= band[0]) & (BAND_CENTRES_CPM * 2 <= band[1])
    assert inside.sum() >= 6
    return np.log10(smoothed[inside] / gd_m3(BAND_CENTRES_CPM[inside], gd0))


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


def test_blend_zero_gives_steps_and_layout_rules() -> None:
    layout = ClassLayout(np.array([0.0, 10.0, 20.0]), np.array([0, 2]))
    a = log_amplitude(layout, np.array([9.99, 10.0]), 0.0)
    np.testing.assert_allclose(a, 0.5 * np.log([16e-6, 256e-6]))
    np.testing.assert_array_equal(layout.class_at(np.array([-1.0, 0.0, 9.99, 10.0, 25.0])),
                                  [0, 0, 0, 2, 2])
    with pytest.raises(ConfigError, match="boundaries"):
        ClassLayout(np.array([0.0, 5.0, 5.0]), np.array([0, 1]))
    with pytest.raises(ConfigError, match=r"0\.\.7"):
        ClassLayout(np.array([0.0, 5.0]), np.array([8]))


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


def test_sorted_searchsorted_equals_numpy() -> None:
    rng = np.random.default_rng(0)
    edges = np.sort(np.concatenate((rng.uniform(0, 100, 60), [5.0, 5.0])))
    s = np.sort(np.concatenate((rng.uniform(-10, 110, 2000), edges[::3])))
    np.testing.assert_array_equal(sorted_searchsorted(edges, s, "left"),
                                  np.searchsorted(edges, s, "left"))
    np.testing.assert_array_equal(sorted_searchsorted(edges, s, "right"),
                                  np.searchsorted(edges, s, "right"))
