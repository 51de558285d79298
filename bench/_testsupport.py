"""Puts ``tests/support`` on ``sys.path`` for the bench scripts (``import _testsupport``).

The naive baselines the benchmarks time (the thesis' enumeration, the
per-customer population reference) and the synthetic profiles they ride are
test support outside the packages (:mod:`testsupport`), not in the wheel.
"""

from __future__ import annotations

import sys
from pathlib import Path

SUPPORT = Path(__file__).resolve().parents[1] / "tests" / "support"
if str(SUPPORT) not in sys.path:
    sys.path.insert(0, str(SUPPORT))
