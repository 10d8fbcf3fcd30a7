"""The plant node in realtime, as real processes: one time line for every stamp it emits,
stale and future command stamps not integrated, duration in wall-clock seconds."""
from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

from hydro_scenarios.orchestration import NodeSet

ROOT = Path(__file__).resolve().parents[2]
PY = sys.executable


def test_realtime_stamps_share_the_wall_clock_and_stale_stamps_are_not_used(tmp_path):
    nodes = NodeSet(tmp_path / 'rt')
    summary = tmp_path / 'rt' / 'summary.json'
    try:
        nodes.start('plant', 'hydro_plants.plant_node', {
            # a 100 ms window: on a loaded machine an honest command can be more than the
            # default 10 ms old and would be counted as stale too; zero stamps (decades old)
            # and future ones (+10 s) are stale whatever the window
            'mode': 'realtime', 'duration': 1.0, 'summary_path': str(summary),
            'watchdog_periods': 100}, namespace='/crane', ends_run=True)
        ctrl = nodes.start_cmd('stamps', [PY, str(ROOT / 'tests' / 'helpers' /
                                                  'stamp_controller.py')])
        nodes.wait(timeout=120)
        os.killpg(ctrl.proc.pid, signal.SIGINT)
        ctrl.proc.wait(timeout=20)
    finally:
        nodes.stop()
    seen = json.loads(ctrl.log.read_text().strip().splitlines()[-1])
    s = json.loads(summary.read_text())
    sup = s['supervisor']
    assert s['finished'] and seen['zero'] > 0 and seen['future'] > 0
    # zero and future stamps: counted as stale, recorded with their reason, never integrated
    assert sup['stale'] == seen['zero'] + seen['future']
    assert sup['event_counts']['stale_command'] == sup['stale']
    reasons = [e['reason'] for e in sup['events'] if e['event'] == 'stale_command']
    assert reasons.count('future') == seen['future'] and reasons.count('stale') == seen['zero']
    assert sup['rejected_nonfinite'] == seen['nan']
    # and out of the command-age statistics (a zero stamp would be decades old)
    assert s['realtime']['command_age_max_s'] <= 100 * 1e-3
    # one time line: the plant's measurement stamps (wall clock), its status stamps and the
    # times of its events
    first, last = seen['js_first_s'], seen['js_last_s']
    assert seen['status'] and seen['status'][-1][1] == 'finished'
    for stamp, message in seen['status']:
        assert first - 0.2 <= stamp, (stamp, message, first)
    assert seen['status'][-1][0] >= last
    for e in sup['events']:
        assert first - 1e-3 <= e['t'] <= last + 1e-3, (e, first, last)


def test_realtime_duration_is_wall_clock_time(tmp_path):
    # at 50 kHz no plant loop keeps the rate: the run still ends after `duration` of wall
    # time, with fewer periods than duration x rate, each integrating the time that passed
    nodes = NodeSet(tmp_path / 'fast')
    summary = tmp_path / 'fast' / 'summary.json'
    try:
        nodes.start('plant', 'hydro_plants.plant_node', {
            'mode': 'realtime', 'duration': 0.5, 'control_rate': 50000.0,
            'min_state_subscribers': 0, 'summary_path': str(summary)},
            namespace='/crane', ends_run=True)
        nodes.wait(timeout=120)
    finally:
        nodes.stop()
    s = json.loads(summary.read_text())
    assert s['finished'] and s['duration_clock'] == 'wall'
    assert s['wall_s'] >= 0.5
    assert 0 < s['periods'] < 0.5 * 50000
    assert s['realtime']['skipped_slots'] > 0 and s['realtime']['deadline_misses'] > 0
    assert 0 < s['simulated_s'] <= s['wall_s']
