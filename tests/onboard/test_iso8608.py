"""Tests of :mod:`onboard.iso8608`: classes, reference PSDs, octave bands, classifier.

References: thesis Table 3.1 (octave-band centres and class means), Table 4.3
(G_d(n0) per class), Eq. 3.14 (straight line), Eq. 3.15 (minimum-distance
classifier); ISO 8608 road classification by G_d(n0) (lower limit, geometric
mean, upper limit).
"""

from __future__ import annotations

import dataclasses
import warnings
from decimal import Decimal

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from onboard.errors import ConfigError
from onboard.iso8608 import (
    BAND_CENTRES_CPM,
    BAND_EDGES_CPM,
    CLASSES,
    N0_CPM,
    WAVINESS,
    band_weights,
    class_index,
    class_limits_m3,
    classify_bands,
    gd_m3,
    gd_n0_m3,
    octave_band_matrix_m3,
    smooth_octave_bands,
)

# thesis Table 3.1, typed as printed: band centres (cycles/m) and the geometric
# mean values G_d(n_c) in 1e-6 m^3, rows b = 1..10, columns A..H.
TABLE_3_1_CENTRES = ("0.00786", "0.0156", "0.0313", "0.0625", "0.125", "0.25", "0.5", "1", "2",
                     "4")
TABLE_3_1 = (
    ("2621", "10486", "41943", "167772", "671089", "2684354", "10737417", "42949668"),
    ("655", "2621", "10486", "41943", "167772", "671089", "2684354", "10737417"),
    ("164", "655", "2621", "10486", "41943", "167772", "671089", "2684354"),
    ("41", "164", "655", "2621", "10486", "41943", "167772", "671089"),
    ("10", "41", "164", "655", "2621", "10486", "41943", "167772"),
    ("2.56", "10", "41", "164", "655", "2621", "10486", "41943"),
    ("0.64", "2.56", "10", "41", "164", "655", "2621", "10486"),
    ("0.16", "0.64", "2.56", "10", "41", "164", "655", "2621"),
    ("0.04", "0.16", "0.64", "2.56", "10", "41", "164", "655"),
    ("0.01", "0.04", "0.16", "0.64", "2.56", "10", "41", "164"),
)
# Entries where the printed figure misses the exact value 16e-6 * 4^k *
# (n_c/0.1)^-2 by more than half a unit of its last digit (exact: 2684354.56,
# 10737418.24, 42949672.96). Each printed figure is one single-precision ulp
# below float32(exact), rounded to an integer (checked below): the thesis
# computed the table in float32 (epsilon 1.19e-7), so these get rtol 2e-7 on
# top of the half unit.
TABLE_3_1_FLOAT32_ENTRIES = {(0, 5), (0, 6), (0, 7), (1, 6), (1, 7), (2, 7)}

# thesis Table 4.3: G_d(n0) in 1e-6 m^3 at n0 = 0.1 cycles/m.
TABLE_4_3 = {"A": 16, "B": 64, "C": 256, "D": 1024, "E": 4096, "F": 16384, "G": 65536,
             "H": 262144}

# ISO 8608 classification by G_d(n0) in 1e-6 m^3: (lower limit, upper limit);
# None where the standard gives no limit (A has no lower, H no upper limit).
ISO_8608_LIMITS = {
    "A": (None, 32), "B": (32, 128), "C": (128, 512), "D": (512, 2048),
    "E": (2048, 8192), "F": (8192, 32768), "G": (32768, 131072), "H": (131072, None),
}

# A fine linear grid of spatial frequencies, as a Welch estimate gives them
# (1e-4 cycles/m = a 10 km segment), wide enough that every band's window
# (one octave either side of the centre, 1/256 .. 8 cycles/m) is covered.
FINE_N_CPM = np.arange(1, 80_001) * 1e-4


def _half_unit(printed: str) -> float:
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0**-decimals


# --- Table 3.1, Table 4.3, limits -------------------------------------------------------


def test_table_3_1_matrix_equals_printed_table() -> None:
    computed_e6 = octave_band_matrix_m3() / 1e-6
    assert computed_e6.shape == (10, 8)
    for b, row in enumerate(TABLE_3_1):
        for c, printed in enumerate(row):
            rtol = 2e-7 if (b, c) in TABLE_3_1_FLOAT32_ENTRIES else 0.0
            np.testing.assert_allclose(
                computed_e6[b, c], float(printed), rtol=rtol, atol=_half_unit(printed),
                err_msg=f"Table 3.1 band {b + 1} class {CLASSES[c]}",
            )


def test_table_3_1_misprinted_entries_are_float32_rounding() -> None:
    # Why the exceptions above get rtol 2e-7: the exact value, held in float32
    # and one ulp low (single-precision arithmetic error), rounds to the
    # printed integer; in double precision they would have been printed exactly.
    computed_e6 = octave_band_matrix_m3() / 1e-6
    for b, c in TABLE_3_1_FLOAT32_ENTRIES:
        exact = computed_e6[b, c]
        assert abs(exact - float(TABLE_3_1[b][c])) > _half_unit(TABLE_3_1[b][c])
        single = np.float32(exact)
        one_ulp_low = float(single) - float(np.spacing(single))
        assert round(one_ulp_low) == int(TABLE_3_1[b][c])


def test_band_centres_are_exact_powers_of_two() -> None:
    # docs/architecture.md §3.2 / thesis Table 3.1: centres 2^k cycles/m, k = -7..2.
    assert np.array_equal(BAND_CENTRES_CPM, 2.0 ** np.arange(-7, 3))
    assert BAND_CENTRES_CPM[0] == 1.0 / 128.0
    np.testing.assert_array_equal(BAND_EDGES_CPM[:, 0], BAND_CENTRES_CPM / np.sqrt(2.0))
    np.testing.assert_array_equal(BAND_EDGES_CPM[:, 1], BAND_CENTRES_CPM * np.sqrt(2.0))
    # Octave bands tile the axis: each upper edge is the next lower edge.
    np.testing.assert_allclose(BAND_EDGES_CPM[:-1, 1], BAND_EDGES_CPM[1:, 0], rtol=1e-15)


def test_printed_band_centres_are_powers_of_two_rounded() -> None:
    # thesis Table 3.1 centres b = 2..10 are 2^k to within half a unit of the
    # printed last digit (0.0313 for 0.03125 rounds half up).
    for printed, centre in zip(TABLE_3_1_CENTRES[1:], BAND_CENTRES_CPM[1:], strict=True):
        half = Decimal(str(_half_unit(printed)))
        assert abs(Decimal(printed) - Decimal(float(centre))) <= half, printed
    # The first centre, 0.00786, stands for 1/128 = 0.0078125 but is not its
    # rounding (that would be 0.00781): it is 0.6 % off, a misprint.
    first = Decimal(TABLE_3_1_CENTRES[0])
    assert abs(first - Decimal(1 / 128)) > Decimal("0.000005")
    assert abs(float(first) * 128.0 - 1.0) < 0.01
    # The printed matrix row 1 proves the thesis computed with 1/128: class A
    # 2621 (1e-6 m^3) is 16 * (0.0078125/0.1)^-2 = 2621.44, whereas 0.00786
    # would give 2589.9, 31 units off.
    assert abs(16.0 * ((1 / 128) / N0_CPM) ** -2 - 2621.0) < 0.5
    assert abs(16.0 * (float(first) / N0_CPM) ** -2 - 2621.0) > 30.0


@pytest.mark.parametrize("letter", CLASSES)
def test_gd_n0_equals_table_4_3(letter: str) -> None:
    # thesis Table 4.3; 16e-6 * 4^k scales by powers of two, so exact.
    k = CLASSES.index(letter)
    np.testing.assert_allclose(gd_n0_m3(letter), TABLE_4_3[letter] * 1e-6, rtol=1e-15)
    assert gd_n0_m3(k) == gd_n0_m3(letter)
    assert gd_n0_m3(letter.lower()) == gd_n0_m3(letter)


@pytest.mark.parametrize("letter", CLASSES)
def test_class_limits_match_iso_8608(letter: str) -> None:
    lower, upper = class_limits_m3(letter)
    iso_lower, iso_upper = ISO_8608_LIMITS[letter]
    # ISO 8608 limits; rtol 1e-15 (the module halves/doubles the centre).
    if iso_lower is not None:
        np.testing.assert_allclose(lower, iso_lower * 1e-6, rtol=1e-15)
    else:
        # The standard starts A at 0; the module returns the geometric 8e-6
        # so that every class spans a factor 4 (documented in class_limits_m3).
        np.testing.assert_allclose(lower, 8e-6, rtol=1e-15)
    if iso_upper is not None:
        np.testing.assert_allclose(upper, iso_upper * 1e-6, rtol=1e-15)
    else:
        np.testing.assert_allclose(upper, 524288e-6, rtol=1e-15)
    # ISO 8608: the class value is the geometric mean of its limits.
    np.testing.assert_allclose(np.sqrt(lower * upper), gd_n0_m3(letter), rtol=1e-15)


def test_class_limits_are_contiguous() -> None:
    for k in range(len(CLASSES) - 1):
        assert class_limits_m3(k)[1] == class_limits_m3(k + 1)[0]


def test_class_lookup_errors() -> None:
    assert class_index(" c ") == 2
    for bad in ("I", "", "AB"):
        with pytest.raises(ConfigError, match=r"A\.\.H"):
            class_index(bad)
    for k in (-1, 8):
        with pytest.raises(ConfigError, match="out of range"):
            gd_n0_m3(k)


def test_gd_line_is_eq_3_14() -> None:
    # thesis Eq. 3.14: G_d(n) = G_d(n0) (n/n0)^-w, w = 2.
    assert N0_CPM == 0.1
    assert WAVINESS == 2.0
    gd0 = gd_n0_m3("C")
    np.testing.assert_allclose(gd_m3(N0_CPM, gd0), gd0, rtol=1e-15)
    n = np.array([0.011, 0.05, 1.0, 2.83])
    np.testing.assert_allclose(gd_m3(2 * n, gd0), gd_m3(n, gd0) / 4.0, rtol=1e-14)
    np.testing.assert_allclose(gd_m3(n, gd0, waviness=3.0), gd0 * (n / 0.1) ** -3.0, rtol=1e-14)


# --- smoothing ---------------------------------------------------------------------------


def test_band_weights_are_normalised_gaussians_of_one_octave_fwhm() -> None:
    w = band_weights(FINE_N_CPM)
    assert w.shape == (10, FINE_N_CPM.size)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, rtol=1e-12)
    for b, centre in enumerate(BAND_CENTRES_CPM):
        outside = (FINE_N_CPM < centre / 2) | (FINE_N_CPM > centre * 2)
        assert np.all(w[b, outside] == 0.0)
    # Half maximum at the band edges n_c * 2^(+-1/2): full width one octave.
    centre = 0.25
    three = band_weights(np.array([centre / np.sqrt(2.0), centre, centre * np.sqrt(2.0)]))
    b = int(np.flatnonzero(BAND_CENTRES_CPM == centre)[0])
    np.testing.assert_allclose(three[b, [0, 2]] / three[b, 1], 0.5, rtol=1e-12)


def test_bands_without_lines_are_nan_and_not_counted() -> None:
    n = np.linspace(0.1, 1.0, 901)
    smoothed, lines = smooth_octave_bands(n, gd_m3(n, gd_n0_m3("B")))
    assert lines.shape == (10,)
    assert np.array_equal(np.isnan(smoothed), lines == 0)
    assert lines[0] == 0 and lines[-1] == 0  # 1/128 and 4 cycles/m windows miss 0.1..1
    result = classify_bands(smoothed)
    assert int(result.bands_used) == int(np.count_nonzero(lines))


def test_dc_line_does_not_enter_the_smoothing() -> None:
    # A Welch PSD starts at n = 0; that line gets no weight in any band.
    with_dc = np.concatenate(([0.0], FINE_N_CPM))
    psd = gd_m3(FINE_N_CPM, gd_n0_m3("D"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s_dc, lines_dc = smooth_octave_bands(with_dc, np.concatenate(([1.0], psd)))
    s, lines = smooth_octave_bands(FINE_N_CPM, psd)
    np.testing.assert_allclose(s_dc, s, rtol=1e-12)
    assert np.array_equal(lines_dc, lines)


def test_smoothing_of_a_stack_equals_row_by_row() -> None:
    psd = np.stack([gd_m3(FINE_N_CPM, gd_n0_m3(k)) for k in range(8)])
    stacked, _ = smooth_octave_bands(FINE_N_CPM, psd)
    assert stacked.shape == (8, 10)
    for k in range(8):
        np.testing.assert_allclose(stacked[k], smooth_octave_bands(FINE_N_CPM, psd[k])[0],
                                   rtol=1e-12)


# --- classifier --------------------------------------------------------------------------


@pytest.mark.parametrize("letter", CLASSES)
def test_pure_iso_line_is_classified_as_its_class(letter: str) -> None:
    k = CLASSES.index(letter)
    gd0 = gd_n0_m3(k)
    smoothed, lines = smooth_octave_bands(FINE_N_CPM, gd_m3(FINE_N_CPM, gd0))
    assert np.all(lines > 100)
    result = classify_bands(smoothed)
    assert int(result.class_index) == k
    assert result.classes == [letter]
    assert int(result.bands_used) == 10
    # Tolerance 1 %: in the continuous limit the Gaussian mean of a w = 2 line
    # sampled on a linear grid is exactly the line at the band centre (line
    # density grows like n, the PSD falls like n^-2, and the window is
    # symmetric in log n, so the two mirror each other). What remains is the
    # Riemann-sum error of the coarsest band (~120 lines), measured at 0.2 %
    # per band and 0.03 % on G_d(n0); 1 % is 1/140 of a class (factor 4).
    np.testing.assert_allclose(smoothed, octave_band_matrix_m3()[:, k], rtol=0.01)
    np.testing.assert_allclose(result.gd_n0_m3, gd0, rtol=0.01)
    assert float(result.distance_log10) < np.log10(1.01)


@pytest.mark.parametrize("k", range(7))
def test_exact_class_boundary_is_a_tie(k: int) -> None:
    # A line at twice a class centre lies on the ISO 8608 limit between class
    # k and k+1: in every band it is a factor 2 from both class means, so the
    # Eq. 3.15 distances are both log10(2) and the boundary is a genuine tie.
    # Which side wins: today (numpy 2.4, x86-64) the upper class, for every k,
    # which agrees with reading the ISO 8608 limits as lower-inclusive
    # [lower, upper). But the two sums differ only in their last bit (1e-16),
    # so the winner hangs on how log10 rounds, which numpy's SIMD paths may do
    # differently on another CPU; the classifier has no explicit tie-break, so
    # only "one of the two neighbours" is a property to test here.
    bands = 2.0 * octave_band_matrix_m3()[:, k]
    logm = np.log10(octave_band_matrix_m3())
    dist = np.abs(np.log10(bands)[:, None] - logm).mean(axis=0)
    np.testing.assert_allclose(dist[k], np.log10(2.0), rtol=1e-12)
    np.testing.assert_allclose(dist[k + 1], np.log10(2.0), rtol=1e-12)
    assert np.all(np.delete(dist, [k, k + 1]) > 0.9)  # every other class is far
    result = classify_bands(bands)
    assert int(result.class_index) in (k, k + 1)
    np.testing.assert_allclose(result.distance_log10, np.log10(2.0), rtol=1e-12)
    # Through the smoothing the 0.02 % discretisation error of the band means
    # decides instead; either neighbour is a correct answer on the boundary.
    smoothed, _ = smooth_octave_bands(FINE_N_CPM, 2.0 * gd_m3(FINE_N_CPM, gd_n0_m3(k)))
    assert int(classify_bands(smoothed).class_index) in (k, k + 1)


@pytest.mark.parametrize("k", range(8))
def test_shift_by_1_9_stays_in_class_2_1_moves(k: int) -> None:
    # The class limits are a factor 2 either side of the centre (ISO 8608).
    line = gd_m3(FINE_N_CPM, gd_n0_m3(k))

    def classify(factor: float) -> int:
        return int(classify_bands(smooth_octave_bands(FINE_N_CPM, factor * line)[0]).class_index)

    assert classify(1.9) == k
    assert classify(1 / 1.9) == k
    assert classify(2.1) == min(k + 1, 7)
    assert classify(1 / 2.1) == max(k - 1, 0)


def test_masked_bands_do_not_vote() -> None:
    bands = octave_band_matrix_m3()[:, 3].copy()  # class D
    bands[:3] = 1e3  # nonsense in the three lowest bands
    mask = np.ones(10, dtype=bool)
    mask[:3] = False
    masked = classify_bands(bands, mask)
    assert int(masked.class_index) == 3
    assert int(masked.bands_used) == 7
    np.testing.assert_allclose(masked.distance_log10, 0.0, atol=1e-12)
    np.testing.assert_allclose(masked.gd_n0_m3, gd_n0_m3("D"), rtol=1e-12)
    unmasked = classify_bands(bands)
    assert int(unmasked.bands_used) == 10
    assert float(unmasked.distance_log10) > 1.0


def test_nan_zero_and_negative_bands_are_not_used() -> None:
    bands = octave_band_matrix_m3()[:, 5].copy()  # class F
    bands[[0, 4, 9]] = [np.nan, 0.0, -1.0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = classify_bands(bands)
    assert int(result.class_index) == 5
    assert int(result.bands_used) == 7
    np.testing.assert_allclose(result.gd_n0_m3, gd_n0_m3("F"), rtol=1e-12)


def test_all_masked_gives_minus_one() -> None:
    bands = octave_band_matrix_m3()[:, 2]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        masked = classify_bands(bands, np.zeros(10, dtype=bool))
        no_lines = classify_bands(np.full(10, np.nan))
    for result in (masked, no_lines):
        assert int(result.class_index) == -1
        assert result.classes == [None]
        assert int(result.bands_used) == 0
        assert np.isnan(result.gd_n0_m3)
        assert np.isnan(result.distance_log10)


def test_stack_of_spectra_shape_k_by_10() -> None:
    matrix = octave_band_matrix_m3()
    stack = np.vstack([matrix.T, np.full((1, 10), np.nan), matrix[:, 4][None, :]])  # (10, 10)
    mask = np.ones_like(stack, dtype=bool)
    mask[-1, :] = False  # last row fully masked
    result = classify_bands(stack, mask)
    assert result.class_index.shape == (10,)
    assert result.gd_n0_m3.shape == (10,)
    assert result.distance_log10.shape == (10,)
    assert result.bands_used.shape == (10,)
    assert result.class_index.tolist() == [0, 1, 2, 3, 4, 5, 6, 7, -1, -1]
    assert result.classes == [*CLASSES, None, None]
    for i in range(8):
        single = classify_bands(stack[i], mask[i])
        assert int(single.class_index) == int(result.class_index[i])
        # rtol 1e-14: a row and the stack may sum the bands in another order.
        np.testing.assert_allclose(single.gd_n0_m3, result.gd_n0_m3[i], rtol=1e-14)


def test_bad_shapes_raise_config_error() -> None:
    with pytest.raises(ConfigError, match="10 columns"):
        classify_bands(np.ones(9))
    with pytest.raises(ConfigError, match="10 columns"):
        classify_bands(np.ones((2, 10)), np.ones(10, dtype=bool))


def test_classification_is_frozen() -> None:
    result = classify_bands(octave_band_matrix_m3()[:, 0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.class_index = np.asarray(3)  # type: ignore[misc]


@settings(max_examples=200, deadline=None)
@given(k=st.integers(0, 7), log2_factor=st.floats(-0.99, 0.99))
def test_any_line_inside_a_class_is_that_class(k: int, log2_factor: float) -> None:
    # A w = 2 line evaluated at the band centres is the class mean times a
    # constant, so Eq. 3.15 picks the class whose limits contain G_d(n0), and
    # G_d(n0) comes back exactly (rtol 1e-12: log10/power round trip).
    gd0 = gd_n0_m3(k) * 2.0**log2_factor
    result = classify_bands(gd_m3(BAND_CENTRES_CPM, gd0))
    assert int(result.class_index) == k
    lower, upper = class_limits_m3(k)
    assert lower < gd0 < upper
    np.testing.assert_allclose(result.gd_n0_m3, gd0, rtol=1e-12)
    np.testing.assert_allclose(result.distance_log10, abs(log2_factor) * np.log10(2.0),
                               rtol=1e-9, atol=1e-12)
