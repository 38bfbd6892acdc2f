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
