"""Benchmark of ``fleet population``: 100,000 synthetic customers x 4 loads.

Prints, with the shipped personas and four vertical damage matrices (thesis
Table 4.6 and three multiples of it, as ``replay damage-matrix`` gives four
loads):

- the time of drawing the population, scoring every customer for the four
  loads (Eq. 4.2) and the report with percentile bootstrap intervals
  (B = 2,000 replicates at P50, P95 and P99 per load), best of 3;
- a naive per-customer Python loop (:mod:`testsupport.population_reference`: one
  customer's histograms and scores with loops and ``math.erf``) timed on a
  subset in the same run, scaled to 100,000 customers, and the ratio; the
  two agree to rounding on that subset (printed);
- the bootstrap by ordinary resampling (N indices per replicate, in blocks)
  against the order-statistic draws used, for one load and percentile;
- the peak memory of one whole run (tracemalloc, which sees numpy's
  allocations).

Target (issue 9): at most 5 s in all. Run: ``.venv/bin/python bench/population.py``.
Not a test: it prints figures and always exits 0.
"""

from __future__ import annotations

import time
import tracemalloc

import _testsupport  # noqa: F401  (puts tests/support, the test-only oracles, on sys.path)
import numpy as np
from _timing import best_of

N_CUSTOMERS = 100_000
N_NAIVE = 1_000
REPLICATES = 2_000
PERCENTILES = (50.0, 95.0, 99.0)
N_RESAMPLE = 50


def main() -> None:
    from testsupport.population_reference import customer_scores

    from fleet.population.bootstrap import bootstrap_ordinals, resample_ordinals
    from fleet.population.personas import load_personas
    from fleet.population.report import build_report
    from fleet.population.sampling import draw_population
    from fleet.population.scores import score_population
    from onboard.damage_matrix import TABLE_4_6_FZ_FRONT, DamageMatrix

    personas = load_personas()
    matrices = [(DamageMatrix.from_array(name, "vertical",
                                         [[None if x is None else x * f for x in row]
                                          for row in TABLE_4_6_FZ_FRONT], source="bench"),
                 "bench")
                for name, f in (("fz_front_n", 1.0), ("fz_rear_n", 0.8), ("fs_front_n", 0.6),
                                ("fs_rear_n", 0.5))]
    only = [m for m, _o in matrices]

    def whole() -> object:
        pop = draw_population(personas, N_CUSTOMERS, 0)
        scores = score_population(pop, only)
        return build_report(pop, scores, matrices, PERCENTILES, replicates=REPLICATES)

    def draw_and_score() -> object:
        return score_population(draw_population(personas, N_CUSTOMERS, 0), only)

    whole()  # warm-up (imports, first allocations)
    t_whole = best_of(whole, 3)
    t_score = best_of(draw_and_score, 3)
    print(f"{N_CUSTOMERS:,} customers x {len(only)} loads, {len(PERCENTILES)} percentiles, "
          f"B = {REPLICATES:,} bootstrap replicates each")
    print(f"  draw + scores:            {t_score:6.3f} s")
    print(f"  draw + scores + report:   {t_whole:6.3f} s   (target <= 5 s)")

    pop = draw_population(personas, N_CUSTOMERS, 0)
    scores = score_population(pop, only)
    subset = range(0, N_CUSTOMERS, N_CUSTOMERS // N_NAIVE)
    t0 = time.perf_counter()
    naive = [customer_scores(pop, k, only) for k in subset]
    t_naive = (time.perf_counter() - t0) * N_CUSTOMERS / len(subset)
    ref = np.array([[s for s, _u in row] for row in naive])
    rel = np.abs(ref - scores.damage_score[list(subset)]).max() / np.abs(ref).max()
    print(f"  naive per-customer loop:  {t_naive:6.1f} s for {N_CUSTOMERS:,} (timed on "
          f"{len(subset):,} customers); vectorised is {t_naive / t_score:.0f}x faster; "
          f"max relative difference {rel:.1e}")

    v = np.sort(scores.damage_score[:, 0])
    r = int(np.ceil(0.95 * v.size))
    rng = np.random.default_rng(1)
    t_exact = best_of(lambda: bootstrap_ordinals(v.size, r, REPLICATES, rng), 3)
    t0 = time.perf_counter()
    resample_ordinals(v, r, N_RESAMPLE, rng)
    t_resample = (time.perf_counter() - t0) * REPLICATES / N_RESAMPLE
    print(f"  bootstrap of P95, B = {REPLICATES:,}: order-statistic draws {t_exact * 1e3:.1f} ms, "
          f"ordinary resampling {t_resample:.1f} s (timed on {N_RESAMPLE} replicates): "
          f"{t_resample / t_exact:.0f}x")

    tracemalloc.start()
    whole()
    _cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"  peak memory of a whole run: {peak / 1e6:.0f} MB "
          f"({peak / N_CUSTOMERS:.0f} bytes per customer)")


if __name__ == "__main__":
    main()
