"""Several machines of one kind in one ROS domain (``run_fleet``, ``machine_tracking.py
--count``): each under its own namespace with its own plant, reference, controller and
simulation clock, one recorder for all. Each machine's recorded samples are those of its own
in-process lockstep run: nothing crosses from one machine to another (topics, clocks)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from hydro_controllers.registry import make_controller
from hydro_controllers.trajectories import default_trajectory
from hydro_msgs_py.interfaces import machine_interface
from hydro_plants.machines import make_adapter
from hydro_recording.bag import open_recording
from hydro_scenarios.inprocess import run_lockstep
from hydro_scenarios.run_report import load_run
from hydro_scenarios.runs import fleet_namespaces, run_fleet

ROOT = Path(__file__).resolve().parents[2]
M = 'forestry_crane'


def _args(**kw):
    base = dict(mode='lockstep', rate=1000.0, duration=1.0, seed=3, plant_params='',
                preset='nominal', load='', watchdog_periods=10, trajectory='', domain_id=None)
    base.update(kw)
    return SimpleNamespace(**base)


def test_two_cranes_in_one_domain_each_run_as_alone(tmp_path):
    out = tmp_path / 'fleet'
    summaries = run_fleet(_args(), out, [{'family': 'smc1_sd', 'id': 'smc1_sd'}], M, 2,
                          quiet=True)
    assert fleet_namespaces(M, 2) == ['/crane1', '/crane2']
    rec = open_recording(out / 'bag')
    positions = []
    for i, (ns, s) in enumerate(zip(['/crane1', '/crane2'], summaries)):
        assert s['finished'] and s['periods'] == 1000, s
        assert s['supervisor']['missed_periods'] == 0 and s['supervisor']['watchdog_trips'] == 0
        # the plant published under its namespace, its clock remapped to <ns>/clock
        assert s['published'][f'{ns}/joint_states'] == 1000
        assert s['published'][f'{ns}/clock'] == 1000 and '/clock' not in s['published']
        for topic in (f'{ns}/joint_states', f'{ns}/command', f'{ns}/clock',
                      f'{ns}/pressure/chamber_a'):
            assert rec.topics[topic].count == 1000, topic     # one recorder kept everything
        d = load_run(out / 'bag', M, namespace=ns)
        local = run_lockstep(make_adapter(M, params_file=None, preset='nominal',
                                          control_period=1e-3, seed=3 + i),
                             make_controller('smc1_sd', machine=M), default_trajectory(M),
                             1.0, 1000.0)
        assert np.array_equal(d.position, local['position']), ns   # the very same samples
        assert np.array_equal(d.command, local['command']), ns
        positions.append(d.position)
    assert '/clock' not in rec.topics and '/crane/joint_states' not in rec.topics
    # two machines, two noise seeds: not one machine recorded twice
    assert not np.array_equal(positions[0], positions[1])


def test_the_scenario_script_runs_k_machines_and_reports_each(tmp_path):
    out = tmp_path / 'run'
    proc = subprocess.run([sys.executable, str(ROOT / 'scenarios' / 'machine_tracking.py'),
                           '--machine', 'pneumatic_cylinder', '--count', '2', '--duration',
                           '0.5', '--out', str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    mi = machine_interface('pneumatic_cylinder')
    for ns in (f'{mi.namespace}1', f'{mi.namespace}2'):
        rep = json.loads((out / ns.strip('/') / 'report.json').read_text())
        assert rep['plant']['periods'] == 250          # 0.5 s at the cylinder's 500 Hz
        assert rep['recording']['path'] == '../bag'
        # the report counts this machine's topics only (the other's are in the same bag)
        assert all(t.startswith(ns + '/') for t in rep['recording']['messages'])
        assert rep['recording']['messages'][f'{ns}/joint_states'] == 250
        assert f'{ns}: RMSE' in proc.stdout
    assert 'ROS_DOMAIN_ID=' in proc.stdout and '2 machines' in proc.stdout


def test_a_count_below_one_is_refused():
    proc = subprocess.run([sys.executable, str(ROOT / 'scenarios' / 'machine_tracking.py'),
                           '--machine', 'forestry_crane', '--count', '-1'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and '--count' in proc.stderr


def test_an_interface_moves_to_a_namespace_with_its_clock_left_to_remapping():
    mi = machine_interface(M)
    assert mi.in_namespace('') is mi and mi.in_namespace('/') is mi
    assert mi.in_namespace(mi.namespace) is mi
    two = mi.in_namespace('crane2')            # a relative name is taken as absolute
    assert two.namespace == '/crane2' and two.joints == mi.joints
    assert two.joint_states == '/crane2/joint_states' and two.command == '/crane2/command'
    assert two.pressure_topics == tuple(t.replace('/crane/', '/crane2/', 1)
                                        for t in mi.pressure_topics)
    assert two.clock == '/clock'               # -r /clock:=/crane2/clock gives it its own
    assert [t for t in two.all_topics() if not t.startswith('/crane2/')] == ['/clock']
