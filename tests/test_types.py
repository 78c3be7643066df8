"""The public modules' type hints hold (mypy; py.typed ships them to users)."""

import subprocess
import sys
from pathlib import Path

SOURCE = Path(__file__).resolve().parent.parent / "src" / "softfall"
PUBLIC = ("__init__.py", "results.py", "result_plots.py", "scenario.py", "soils.py", "batch.py",
          "sweep.py", "simulate.py")


def test_public_modules_type_check(tmp_path):
    check = subprocess.run(
        [sys.executable, "-m", "mypy", "--ignore-missing-imports", "--cache-dir",
         str(tmp_path), *(str(SOURCE / name) for name in PUBLIC)],
        capture_output=True, text=True, timeout=300)
    assert check.returncode == 0, check.stdout[-3000:]
    assert (SOURCE / "py.typed").is_file()
