"""Tests of onboard.profile: ISO 8608 class of an elevation profile (thesis Section 3.2.4)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from onboard.errors import ConfigError, InputError
from onboard.iso8608 import BAND_CENTRES_CPM, CLASSES, gd_m3, gd_n0_m3
from onboard.profile import (
    DEFAULT_WINDOW_M,
    ProfileClassification,
    classify_profile,
    profile_psd,
    usable_bands,
)


def _spectrum(
    cls: int, length_m: float, ds_m: float, band_cpm: tuple[float, float], seed: int,
    one_sided_factor: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lines n_i = i / length, amplitudes A_i and random phases of an ISO 8608 road."""
    n = round(length_m / ds_m)
    dn = 1.0 / (n * ds_m)
    n_cpm = np.arange(n // 2 + 1) * dn
    inside = (n_cpm >= band_cpm[0]) & (n_cpm <= band_cpm[1])
    amplitude = np.zeros_like(n_cpm)
    amplitude[inside] = np.sqrt(one_sided_factor * gd_m3(n_cpm[inside], gd_n0_m3(cls)) * dn)
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, n_cpm.size)
    return n_cpm, amplitude, phase


def _road(
    cls: int,
    length_m: float = 4096.0,
    ds_m: float = 0.01,
    band_cpm: tuple[float, float] = (0.005, 10.0),
    seed: int = 0,
    one_sided_factor: float = 2.0,
) -> np.ndarray:
    """ISO 8608 road by sine superposition z(s) = sum A_i cos(2 pi n_i s + phi_i).

    ``A_i = sqrt(2 G_d(n_i) dn)`` makes ``G_d`` the one-sided PSD (docs/architecture.md §3.3);
    ``one_sided_factor=1`` gives the thesis' Eq. 4.5, which omits the 2. The
    sum over the lines ``n_i = i / length`` is evaluated with an inverse FFT
    (``test_road_helper_is_sine_superposition`` checks that it is the sum).
    """
    _, amplitude, phase = _spectrum(cls, length_m, ds_m, band_cpm, seed, one_sided_factor)
    n = round(length_m / ds_m)
    return np.fft.irfft(0.5 * n * amplitude * np.exp(1j * phase), n)


def test_road_helper_is_sine_superposition() -> None:
    # Short road so that the explicit sum of cosines is cheap.
    length_m, ds_m = 20.0, 0.05
    z = _road(2, length_m, ds_m, band_cpm=(0.1, 8.0), seed=3)
    n_cpm, amplitude, phase = _spectrum(2, length_m, ds_m, (0.1, 8.0), 3, 2.0)
    s_m = np.arange(z.size) * ds_m
    direct = (amplitude * np.cos(2 * np.pi * np.outer(s_m, n_cpm) + phase)).sum(axis=1)
    np.testing.assert_allclose(z, direct, rtol=0, atol=1e-12)


@pytest.mark.parametrize("cls", range(len(CLASSES)))
def test_synthetic_road_of_every_class(cls: int) -> None:
    z = _road(cls, seed=100 + cls)
    result = classify_profile(z, 0.01)
    assert isinstance(result, ProfileClassification)
    assert result.road_class == CLASSES[cls]
    assert result.bands_used == 10  # a 1024 m window resolves all ten bands
    # Acceptance: G_d(n0) within 10 % (measured: within 3 % for these seeds).
    assert result.gd_n0_m3 == pytest.approx(gd_n0_m3(cls), rel=0.10)
    assert result.reason is None
    assert result.segments == ()


def test_thesis_amplitude_gives_half_the_psd() -> None:
    # Thesis Eq. 4.5 uses A_i = sqrt(G_d dn): the road's one-sided PSD is then
    # G_d / 2, i.e. on the lower boundary of its class (docs/architecture.md §3.3).
    correct = classify_profile(_road(2, seed=7), 0.01)
    thesis = classify_profile(_road(2, seed=7, one_sided_factor=1.0), 0.01)
    assert thesis.gd_n0_m3 == pytest.approx(0.5 * gd_n0_m3("C"), rel=0.10)
    assert thesis.gd_n0_m3 / correct.gd_n0_m3 == pytest.approx(0.5, rel=1e-9)


def test_white_noise_psd_is_one_sided_in_m3() -> None:
    # One-sided density of white noise with variance sigma^2 sampled every ds:
    # 2 sigma^2 ds m^3 at every line (scipy.signal.welch convention).
    sigma_m, ds_m = 0.003, 0.02
    z = np.random.default_rng(1).normal(0.0, sigma_m, 200_000)
    n_cpm, psd = profile_psd(z, ds_m, window_m=50.0)
    assert n_cpm[-1] == pytest.approx(1.0 / (2 * ds_m))
    inner = psd[5:-5]
    assert inner.mean() == pytest.approx(2 * sigma_m**2 * ds_m, rel=0.02)


def test_spatial_psd_equals_temporal_psd_times_speed() -> None:
    # G_d(n) = v G_t(f) at f = v n: the same profile driven at 20 m/s.
    z = _road(3, length_m=512.0, seed=2)
    ds_m, speed_mps = 0.01, 20.0
    n_cpm, g_d = profile_psd(z, ds_m, window_m=100.0)
    f_hz, g_t = signal.welch(z, fs=speed_mps / ds_m, window="hann", nperseg=10_000,
                             detrend="linear")
    np.testing.assert_allclose(f_hz / speed_mps, n_cpm, rtol=1e-12)
    # atol: round-off of the FFT far above the road's content (PSD ~1e-28 m^3)
    np.testing.assert_allclose(g_t * speed_mps, g_d, rtol=1e-10, atol=1e-15 * g_d.max())


def test_psd_of_several_lines_is_their_mean() -> None:
    a, b = _road(2, 300.0, seed=1), _road(4, 300.0, seed=2)
    _, both = profile_psd(np.column_stack([a, b]), 0.01, window_m=100.0)
    _, psd_a = profile_psd(a, 0.01, window_m=100.0)
    _, psd_b = profile_psd(b, 0.01, window_m=100.0)
    # atol: round-off of the FFT far above the roads' content (PSD ~1e-28 m^3)
    np.testing.assert_allclose(both, 0.5 * (psd_a + psd_b), rtol=1e-10, atol=1e-15 * both.max())


def test_grade_does_not_count_as_roughness() -> None:
    z = _road(3, 2048.0, seed=5)
    s_m = np.arange(z.size) * 0.01
    flat = classify_profile(z, 0.01)
    graded = classify_profile(z + 0.05 * s_m + 12.0, 0.01)  # 5 % grade, offset
    assert graded.road_class == flat.road_class == "D"
    assert graded.gd_n0_m3 == pytest.approx(flat.gd_n0_m3, rel=1e-6)


# --- band rules -------------------------------------------------------------


def test_default_window_resolves_all_bands_at_1cm() -> None:
    assert usable_bands(DEFAULT_WINDOW_M, 0.01).all()


def test_lowest_band_needs_three_cycles_per_window_on_its_skirt() -> None:
    # A 10 m window: lowest line 3/10 = 0.3 cycles/m. Band 1/2 (skirt from
    # 1/4) is out, band 1 (skirt from 1/2) is in.
    mask = usable_bands(10.0, 0.01)
    np.testing.assert_array_equal(mask, BAND_CENTRES_CPM >= 1.0)
    # The rule at its boundary: band 1/128 has its skirt at 1/256 cycles/m and
    # needs 3 * 256 = 768 m.
    assert usable_bands(768.0, 0.01)[0]
    assert not usable_bands(767.0, 0.01)[0]
    # min_cycles scales the limit: 6 cycles need 1536 m.
    assert not usable_bands(1024.0, 0.01, min_cycles=6.0)[0]
    assert usable_bands(1536.0, 0.01, min_cycles=6.0)[0]


def test_highest_band_needs_margin_below_nyquist() -> None:
    # Band 4 cycles/m has its skirt at 8 cycles/m: 0.8 * 1/(2 ds) >= 8 needs
    # ds <= 5 cm; at 10 cm (Nyquist 5) the top band is 2 cycles/m (skirt 4).
    assert usable_bands(1024.0, 0.05)[-1]
    assert not usable_bands(1024.0, 0.051)[-1]
    coarse = usable_bands(1024.0, 0.10)
    np.testing.assert_array_equal(coarse, BAND_CENTRES_CPM <= 2.0)
    # With the whole Nyquist range allowed, 6.25 cm is enough.
    assert usable_bands(1024.0, 0.0625, nyquist_fraction=1.0)[-1]


def test_masked_band_does_not_vote() -> None:
    # A class-C road with content up to 4.9 cycles/m, with and without a 1 cm
    # washboard ripple at 4.5 cycles/m, which only the 4 cycles/m band sees
    # (its skirt is 2..8 cycles/m; the 2 cycles/m band ends at 4).
    def road(ds_m: float, ripple_m: float) -> np.ndarray:
        z = _road(2, 4096.0, ds_m, band_cpm=(0.003, 4.9), seed=11)
        return z + ripple_m * np.sin(2 * np.pi * 4.5 * np.arange(z.size) * ds_m)

    # At 5 cm the 4 cycles/m band votes, and the ripple raises G_d(n0).
    fine, fine_ripple = (classify_profile(road(0.05, r), 0.05) for r in (0.0, 1e-2))
    assert fine_ripple.band_mask[-1] and fine_ripple.bands_used == 10
    assert fine_ripple.gd_n0_m3 > 1.3 * fine.gd_n0_m3
    # At 10 cm that band is masked: the ripple changes nothing.
    coarse, coarse_ripple = (classify_profile(road(0.10, r), 0.10) for r in (0.0, 1e-2))
    assert not coarse_ripple.band_mask[-1] and coarse_ripple.bands_used == 9
    assert coarse_ripple.gd_n0_m3 == pytest.approx(coarse.gd_n0_m3, rel=1e-6)
    assert coarse_ripple.road_class == "C"
    assert coarse_ripple.gd_n0_m3 == pytest.approx(gd_n0_m3("C"), rel=0.10)


def test_short_profile_votes_with_the_bands_it_resolves() -> None:
    z = _road(4, 10.0, seed=4, band_cpm=(0.1, 10.0))
    result = classify_profile(z, 0.01)
    assert result.window_m == pytest.approx(10.0)
    np.testing.assert_array_equal(result.band_mask, usable_bands(10.0, 0.01))
    assert result.bands_used == 3


@pytest.mark.parametrize(
    ("length_m", "ds_m", "needs"),
    [
        (1.0, 0.01, "(4 cycles/m) needs >= 1.5 m"),  # skirt 2 cycles/m: 3 / 2
        (0.02, 0.01, "(4 cycles/m) needs >= 1.5 m"),  # two samples
        (20.0, 0.5, "(0.25 cycles/m) needs >= 24 m"),  # coarse: skirt 1/8, 3 * 8
        (90.0, 30.0, "spacing must be <= 25.6 m"),  # 0.8 / (4 / 128)
    ],
)
def test_profile_without_usable_band_has_no_class(
    length_m: float, ds_m: float, needs: str
) -> None:
    z = np.sin(np.arange(round(length_m / ds_m)) * 0.3) * 1e-3
    result = classify_profile(z, ds_m)
    assert result.road_class is None
    assert result.bands_used == 0
    assert np.isnan(result.gd_n0_m3)
    assert result.reason is not None and "resolves no ISO 8608 octave band" in result.reason
    assert needs in result.reason


def test_nan_is_rejected_naming_how_many() -> None:
    z = _road(2, 100.0, seed=1)
    z[[500, 501, 9000]] = np.nan
    with pytest.raises(InputError, match=r"3 NaN.*s = 5\.000 m"):
        classify_profile(z, 0.01)
    with pytest.raises(InputError, match="3 NaN"):
        profile_psd(z, 0.01)


@pytest.mark.parametrize("bad", [0.0, -0.01, float("nan")])
def test_bad_spacing_is_a_config_error(bad: float) -> None:
    with pytest.raises(ConfigError, match="ds_m"):
        classify_profile(np.zeros(100), bad)


def test_bad_segment_length_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="segment_length_m"):
        classify_profile(np.zeros(1000), 0.01, segment_length_m=0.0)


def test_wrong_shape_is_an_input_error() -> None:
    with pytest.raises(InputError, match="shape"):
        classify_profile(np.zeros((2, 3, 4)), 0.01)


# --- segments -----------------------------------------------------------------


def test_segments_of_a_piecewise_road() -> None:
    # 200 m of class B, 200 m of class E and a 50 m remainder of class E.
    b = _road(1, 1024.0, seed=21)
    e = _road(4, 1024.0, seed=22)
    z = np.concatenate([b[:20_000], e[20_000:45_000]])
    result = classify_profile(z, 0.01, segment_length_m=200.0)
    assert [s.road_class for s in result.segments] == ["B", "E", "E"]
    assert [s.start_m for s in result.segments] == pytest.approx([0.0, 200.0, 400.0])
    assert [s.length_m for s in result.segments] == pytest.approx([200.0, 200.0, 50.0])
    # A 200 m window resolves bands 1/32..4 cycles/m, 50 m bands 1/8..4.
    assert [s.bands_used for s in result.segments] == [8, 8, 6]
    first, second, _ = result.segments
    # A single 200 m window is noisy: within a factor 1.5 (20 seeds tried:
    # 0.77..1.26), far inside the class's factor 2.
    assert first.gd_n0_m3 == pytest.approx(gd_n0_m3("B"), rel=0.5)
    assert second.gd_n0_m3 == pytest.approx(gd_n0_m3("E"), rel=0.5)
    assert all(s.reason is None for s in result.segments)


def test_too_short_last_segment_has_no_class() -> None:
    z = _road(3, 101.0, seed=9)
    result = classify_profile(z, 0.01, segment_length_m=100.0)
    assert [s.road_class for s in result.segments] == ["D", None]
    last = result.segments[-1]
    assert last.length_m == pytest.approx(1.0)
    assert last.bands_used == 0 and np.isnan(last.gd_n0_m3)
    assert last.reason is not None
    assert result.road_class == "D"  # the whole profile still has a class


def test_flat_profile_has_no_class() -> None:
    # Exactly zero PSD in every band: no class can be fitted (log10 of 0). A
    # profile that is flat but for round-off reads class A, the smoothest.
    result = classify_profile(np.zeros(20_000), 0.01, segment_length_m=100.0)
    assert result.road_class is None and result.bands_used == 0
    assert result.reason is not None and "flat" in result.reason
    assert [s.road_class for s in result.segments] == [None, None]
