"""Scenario arguments: --duration means simulated seconds in lockstep and wall-clock seconds
in realtime (what the plant does with it), and a run needs an end (> 0)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ('crane_tracking.py', 'crane_swap.py', 'crane_compare.py', 'pneumatic_tracking.py')


@pytest.mark.parametrize('script', SCRIPTS)
def test_duration_help_says_what_it_means_in_each_mode(script):
    proc = subprocess.run([sys.executable, str(ROOT / 'scenarios' / script), '--help'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0
    text = ' '.join(proc.stdout.split())
    assert 'simulated seconds in lockstep, wall-clock seconds from the moment time starts ' \
           'in realtime' in text, text


@pytest.mark.parametrize('value', ['0', '-1', 'nan', 'inf', 'ten'])
def test_a_duration_without_an_end_is_refused(value):
    import argparse

    from hydro_scenarios.runs import add_common_args
    ap = argparse.ArgumentParser()
    add_common_args(ap, 'forestry_crane')
    with pytest.raises(SystemExit) as exc:
        ap.parse_args(['--duration', value])
    assert exc.value.code == 2
    assert ap.parse_args(['--duration', '2.5']).duration == 2.5
