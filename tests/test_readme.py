"""The README stays true: its first command works end to end, its topic table matches the
contract, and every scenario's --help runs."""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hydro_msgs_py.interfaces import installed_interfaces, topic_type

MACHINES = installed_interfaces()

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / 'README.md').read_text()


def fenced_blocks(text: str) -> list[str]:
    return re.findall(r'```bash\n(.*?)```', text, flags=re.S)


def test_first_two_blocks_are_the_main_job_and_the_tests():
    blocks = fenced_blocks(README)
    assert 'setup.sh' in blocks[0] and 'scenarios/' in blocks[0]
    assert 'setup.sh' in blocks[1] and 'pytest' in blocks[1]
    ci = (ROOT / '.ci' / 'run').read_text()
    assert blocks[1].strip() in ci


def test_readme_main_job_runs_end_to_end():
    cmd = fenced_blocks(README)[0].strip()
    proc = subprocess.run(['bash', '-c', cmd], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    m = re.search(r'run folder: (\S+)', proc.stdout)
    assert m, proc.stdout
    run = ROOT / m.group(1)
    try:
        report = json.loads((run / 'report.json').read_text())
        assert report['plant']['periods'] == 10000
        assert report['metrics']['rmse'] < 0.01
        for png in ('tracking.png', 'error.png', 'command.png', 'pressures.png'):
            assert (run / png).stat().st_size > 1000
        assert (run / 'bag' / 'metadata.yaml').exists()
    finally:
        shutil.rmtree(run, ignore_errors=True)


@pytest.mark.parametrize('machine', sorted(MACHINES))
def test_topic_table_lists_every_topic_with_its_type(machine):
    mi = MACHINES[machine]
    for topic in mi.all_topics():
        row = next((line for line in README.splitlines() if line.startswith(f'| `{topic}`')), None)
        assert row is not None, f'{topic} missing from the README topic table'
        assert f'`{topic_type(mi, topic)}`' in row, f'{topic}: wrong type in README'


@pytest.mark.parametrize('script', sorted(p.name for p in (ROOT / 'scenarios').glob('*.py')))
def test_scenario_help(script):
    proc = subprocess.run([sys.executable, str(ROOT / 'scenarios' / script), '--help'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and 'usage' in proc.stdout
