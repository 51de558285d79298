"""Tests of onboard.simulation.road: the one ISO 8608 road generator (thesis Section 4.2.3).

Its two callers are replay's tracks (``replay.road.RoadGenerator``, tested in
tests/replay/test_road.py) and the ride simulator's roads
(:func:`piecewise_road`, :func:`stationary_road`).
"""

from __future__ import annotations

import numpy as np
import pytest

from onboard.errors import ConfigError
from onboard.iso8608 import gd_m3, gd_n0_m3
from onboard.simulation.road import (
    ClassLayout,
    fft_road_m,
    fft_spectrum,
    iso_sines,
    log_amplitude,
    piecewise_road,
    sine_sum_grid_m,
    sine_sum_m,
    sorted_searchsorted,
    stationary_road,
)
from onboard.testing import octave_deviation_log10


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


def test_sorted_searchsorted_equals_numpy() -> None:
    rng = np.random.default_rng(0)
    edges = np.sort(np.concatenate((rng.uniform(0, 100, 60), [5.0, 5.0])))
    s = np.sort(np.concatenate((rng.uniform(-10, 110, 2000), edges[::3])))
    np.testing.assert_array_equal(sorted_searchsorted(edges, s, "left"),
                                  np.searchsorted(edges, s, "left"))
    np.testing.assert_array_equal(sorted_searchsorted(edges, s, "right"),
                                  np.searchsorted(edges, s, "right"))


def test_cosine_wave_and_even_length_keep_the_lines() -> None:
    # The simulator's options: the same lines (one per bin of the smallest even
    # FFT length), summed as cosines of the same phases.
    n, ds = 1001, 0.05
    spec = fft_spectrum(n, ds, 2.0, n_max_cpm=8.0, seed=2, fft_length="even")
    assert 1.0 / float(np.mean(np.diff(spec.n_cpm))) == pytest.approx(1002 * ds)
    # One phase per bin of the 1002-point FFT, drawn in order from default_rng(seed).
    bins = np.rint(spec.n_cpm * 1002 * ds).astype(int)
    np.testing.assert_array_equal(
        spec.phase_rad, np.random.default_rng(2).uniform(0.0, 2.0 * np.pi, 502)[bins])
    z = fft_road_m(n, ds, 2.0, n_max_cpm=8.0, seed=2, fft_length="even", wave="cos")
    # cos(t + phi) = sin(t + phi + pi/2)
    shifted = spec.__class__(spec.n_cpm, spec.amplitude_m, spec.phase_rad + 0.5 * np.pi)
    plain = sine_sum_m(shifted, np.arange(n) * ds)
    np.testing.assert_allclose(z, plain, rtol=0, atol=1e-12 * spec.amplitude_m.sum())
    with pytest.raises(ConfigError, match="fft_length"):
        fft_road_m(n, ds, fft_length="odd")
    with pytest.raises(ConfigError, match="wave"):
        fft_road_m(n, ds, wave="square")
    with pytest.raises(ConfigError, match="transition"):
        log_amplitude(ClassLayout.uniform("C", 10.0), np.arange(3.0), 1.0, transition="step")


def _octave_deviation(z: np.ndarray, ds: float, gd0: float, band: tuple[float, float]
                      ) -> np.ndarray:
    """log10(smoothed Welch PSD / G_d) at the octave centres inside the band (at least 8)."""
    return octave_deviation_log10(z, ds, gd0, band, min_bands=8)


@pytest.mark.parametrize("cls", ["B", "D"])
def test_simulator_roads_have_the_iso_8608_psd_of_their_class(cls: str) -> None:
    # Acceptance of issue 6, as for replay's roads (tests/replay/test_road.py):
    # the Welch PSD lies within 0.1 decade of G_d (ISO 8608 class centre,
    # thesis Table 4.3) at every octave centre inside the band. 20 km at 1 cm,
    # the simulator's band 0.005-10 cycles/m (octaves 1/64 .. 4 cycles/m).
    road = stationary_road(cls, 20_000.0, seed=7)
    dev = _octave_deviation(road.z_m, road.ds_m, gd_n0_m3(cls), (0.005, 10.0))
    assert np.max(np.abs(dev)) < 0.1
    thesis = stationary_road(cls, 20_000.0, seed=7, amplitude="thesis")
    # Eq. 4.5's amplitude: half the PSD, log10(1/2) = -0.301 (docs/architecture.md §3.3).
    np.testing.assert_allclose(_octave_deviation(thesis.z_m, thesis.ds_m, gd_n0_m3(cls),
                                                 (0.005, 10.0)), np.log10(0.5), atol=0.1)


def test_piecewise_road_scales_one_unit_road_by_class() -> None:
    road = piecewise_road([(100.0, "B"), (50.0, "E"), (100.0, "C")], seed=3)
    unit = stationary_road(0, 250.0, seed=3).z_m / np.sqrt(gd_n0_m3("A"))
    s = np.arange(road.z_m.size) * road.ds_m
    for lo, hi, cls in ((0.0, 99.0, "B"), (101.0, 149.0, "E"), (151.0, 250.0, "C")):
        sel = (s > lo) & (s < hi)
        np.testing.assert_allclose(road.z_m[sel], unit[sel] * np.sqrt(gd_n0_m3(cls)),
                                   rtol=1e-12, atol=1e-15)
        assert np.all(road.class_index[sel] == "ABCDEFGH".index(cls))
    # The raised cosine over 2 m: a continuous scale, no step at 100 m.
    scale = np.exp(log_amplitude(ClassLayout(np.array([0.0, 100.0, 150.0, 250.0]),
                                             np.array([1, 4, 2])), s, 2.0, "cosine"))
    assert np.max(np.abs(np.diff(np.log(scale)))) < np.log(8.0) * np.pi / 2 / 2.0 * 0.01 * 1.01


# The simulator's roads before the generator was shared (computed at commit
# f19ad9c, where onboard.testing had its own inverse FFT): nine samples spread
# over the road and the rms. Same phases, same FFT length, same convention;
# the arithmetic of the lines now is replay's, so equal to rounding: 1e-12 of
# the rms (another draw or phase convention changes every sample by O(rms)).
_SIM_REFERENCE = {
    "stationary C": ([-0.008163309821120297, 0.012890957188644353, -0.0009138621160282836,
                      0.0062792220215925915, -0.017556937794185913, 0.0007422681881431291,
                      -0.004164268312015162, -0.015225271639651004, -0.007848788937762185],
                     0.02010435876665183),
    "stationary D thesis": ([0.00974561778142958, 0.008355355077728463, 0.034477621602010344,
                             -0.01946401332008474, -0.0025742634633962765,
                             0.07174910561830589, -0.013155284474005916,
                             0.005401172140388573, 0.009734605817639717],
                            0.03316868492432792),
    "piecewise B D C": ([-0.0006814355531683939, 0.006016328353163428, 0.003001806585174452,
                         0.10229672409634424, 0.007234438144040457, 0.019033290981756018,
                         -0.037123057899392735, 0.016096972659192677,
                         -0.002206617293351514],
                        0.032934737106794225),
}


@pytest.mark.parametrize("case", sorted(_SIM_REFERENCE))
def test_simulator_roads_are_unchanged_for_a_seed(case: str) -> None:
    if case == "stationary C":
        z = stationary_road("C", 400.0, seed=1).z_m
    elif case == "stationary D thesis":
        z = stationary_road("D", 333.3, seed=7, amplitude="thesis").z_m
    else:
        z = piecewise_road([(150.0, "B"), (150.0, "D"), (150.0, "C")], seed=4).z_m
    samples, rms = _SIM_REFERENCE[case]
    idx = np.linspace(0, z.size - 1, 9).astype(int)
    np.testing.assert_allclose(z[idx], samples, rtol=0, atol=1e-12 * rms)
    assert float(np.sqrt(np.mean(z**2))) == pytest.approx(rms, rel=1e-12)
