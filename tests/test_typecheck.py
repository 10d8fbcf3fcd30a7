"""The generic modules type-check with mypy (configuration and the list of checked modules in
mypy.ini at the repository root; mypy is pinned in requirements.lock and installed into the
virtual environment by setup.sh)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MYPY = Path(sys.executable).parent / 'mypy'


def test_mypy_passes(tmp_path):
    assert MYPY.is_file(), (f'mypy is not installed beside {sys.executable} ({MYPY} missing); '
                            'run ./setup.sh, which installs the pinned mypy of requirements.lock')
    proc = subprocess.run([str(MYPY), '--config-file', 'mypy.ini',
                           '--cache-dir', str(tmp_path / 'mypy_cache')],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f'mypy failed:\n{proc.stdout}{proc.stderr}'
