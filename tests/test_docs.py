"""The generated reference pages match their sources."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_vehicle_file_reference_is_up_to_date():
    rc = subprocess.run([sys.executable, str(ROOT / "tools" / "gen_vehicle_doc.py"), "--check"], capture_output=True,
                        text=True)
    assert rc.returncode == 0, rc.stderr


def test_metrics_page_names_every_registered_metric():
    from kcengine.analysis.metrics import LOAD_CASES, METRICS

    text = (ROOT / "docs" / "metrics.md").read_text(encoding="utf-8")
    suffixes = tuple(f" ({case})" for case in LOAD_CASES)
    missing = set()
    for name in METRICS:
        base = next((name[: -len(s)] for s in suffixes if name.endswith(s)), name)
        if base not in text:
            missing.add(base)
    assert not missing
