"""Building the command tree stays cheap: ``motoprofile X --help`` must not load the science.

Every command of the README tour pays the parser's imports once per call (the
tour has about 40). When ``onboard.cli.simulate`` imported ``onboard.can.play``
at its top, each call loaded onboard.can, the classifier, scipy.signal and
python-control (2.2 s) and the README tour took twice as long. Command modules
import what their ``run`` needs inside it.
"""

from __future__ import annotations

import json
import subprocess
import sys

HEAVY = ("scipy", "control", "can", "cantools", "matplotlib", "fastapi", "sqlalchemy",
         "httpx", "mcap", "onboard.can", "onboard.pipeline", "onboard.roughness",
         "replay.loads", "fleet.app", "fleet.db")


def test_building_the_command_tree_imports_no_heavy_module() -> None:
    code = ("import json, sys\nimport motoprofile.cli as c\nc.build_parser()\n"
            "print(json.dumps(sorted(sys.modules)))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    loaded = json.loads(done.stdout)
    heavy = sorted(m for m in loaded if m.startswith(HEAVY) and
                   any(m == h or m.startswith(h + ".") for h in HEAVY))
    assert heavy == [], f"building the parser imported {heavy}"
