"""A batch work function for test_classify_batch.py, importable by a pool's workers: the
item whose path ends in ``kill.blf`` kills its worker process, the others are done."""

from __future__ import annotations

import os

from onboard.batch import BatchItem, BatchOutcome


def work(item: BatchItem) -> BatchOutcome:
    if item.path.name.endswith("kill.blf"):
        os._exit(9)  # as the kernel's OOM killer would end it
    return BatchOutcome(str(item.path), "done", peak_rss_mib=float(os.getpid()))
