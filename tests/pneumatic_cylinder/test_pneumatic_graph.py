"""The pneumatic cylinder through the ROS node graph: one case of the Tables I-VI matrix in
lockstep gives the same tracking error (the same samples) as its in-process run; the plant
node runs the machine at 500 Hz by default, lockstep and realtime."""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from hydro_recording.bag import open_recording
from hydro_scenarios.run_report import load_run
from hydro_scenarios.pneumatic_cylinder import experiment as pn
from hydro_scenarios.runs import run_machine
from hydro_scenarios.orchestration import NodeSet


def test_graph_case_gives_the_in_process_tracking_error(tmp_path):
    case = pn.Case('I', 'sine_0.5Hz', 'smcn')
    graph = pn.run_case_graph(case, seed=3, out=tmp_path / 'graph', duration=3.0)
    local = pn.run_case_inprocess(case, seed=3, duration=3.0)
    s = graph['plant_summary']
    assert s['finished'] and s['periods'] == 1500 and s['control_rate_hz'] == 500.0
    assert s['supervisor']['missed_periods'] == 0 and s['late_commands'] == 0
    assert graph['samples'] == 1500 and graph['complete']
    assert graph['rmse_mm'] == pytest.approx(local['rmse_mm'], rel=1e-12, abs=1e-12)
    assert local['rmse_mm'] > 0.01                       # a real tracking error, not zero
    d = load_run(tmp_path / 'graph' / 'bag', pn.MACHINE)
    run = local['run']
    assert np.array_equal(d.position, run['position'])   # the very same encoder samples
    assert np.array_equal(d.command, run['command'])
    assert np.array_equal(d.pressures['chamber_a'], run['pressure_chamber_a'])
    rec = open_recording(tmp_path / 'graph' / 'bag')
    for topic in ('/pneumatic/joint_states', '/pneumatic/pressure/chamber_a',
                  '/pneumatic/pressure/chamber_b', '/pneumatic/command', '/clock'):
        assert rec.topics[topic].count == 1500, topic
    # recorded in simulation time (lockstep): 0 to 2.998 s, each sample at its period
    assert rec.start_ns == 0 and rec.end_ns == 2_998_000_000
    assert all(log == stamp for log, stamp, _ in rec.messages('/pneumatic/joint_states'))


def test_realtime_closed_loop_at_500_hz(tmp_path):
    args = SimpleNamespace(mode='realtime', rate=500.0, duration=1.5, seed=0, plant_params='',
                           preset='horizontal_5.8kg', load='', watchdog_periods=10,
                           trajectory=json.dumps(pn.trajectory_spec('sine_0.5Hz')),
                           domain_id=None)
    s = run_machine(args, tmp_path / 'rt', [{'family': 'smcl', 'id': 'smcl'}], pn.MACHINE,
                    quiet=True)
    # realtime: 1.5 s of wall time at 500 Hz, 750 ticks at most (late ticks are not made up)
    assert s['finished'] and 0 < s['periods'] <= 751 and s['mode'] == 'realtime'
    assert s['control_rate_hz'] == 500.0
    assert s['realtime']['command_age_mean_s'] > 0
    assert open_recording(tmp_path / 'rt' / 'bag').topics['/pneumatic/command'].count > 500


def test_plant_node_defaults_to_the_rigs_500_hz(tmp_path):
    nodes = NodeSet(tmp_path / 'plant')
    summary = tmp_path / 'plant' / 'summary.json'
    try:
        nodes.start('plant', 'hydro_plants.plant_node', {
            'machine': 'pneumatic_cylinder', 'mode': 'realtime', 'duration': 0.4,
            'min_state_subscribers': 0, 'summary_path': str(summary)},
            namespace='/pneumatic', ends_run=True)
        nodes.wait(timeout=60)
    finally:
        nodes.stop()
    s = json.loads(summary.read_text())
    # 0.4 s of wall time at 500 Hz: 200 ticks at most (late ticks are not made up)
    assert s['control_rate_hz'] == 500.0 and 0 < s['periods'] <= 201
    assert s['published']['/pneumatic/joint_states'] == s['periods']
    assert s['supervisor']['watchdog_trips'] == 1      # no controller: the valve goes neutral
