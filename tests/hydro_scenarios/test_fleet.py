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


def test_a_machine_in_its_own_namespace_records_in_its_own_simulation_time(tmp_path):
    """One crane at /crane2 with its clock at /crane2/clock, recorded by a recorder of its own
    in that namespace with use_sim_time (as `ros2 bag record --use-sim-time` would be started
    there): the recorder's time line is the remapped clock, so every measurement is logged at
    its own simulation stamp."""
    from hydro_scenarios.orchestration import LOCAL, NodeSet
    from hydro_scenarios.runs import start_loop
    out = tmp_path / 'ns'
    remaps = {'/clock': '/crane2/clock'}
    mi = machine_interface(M).in_namespace('/crane2')
    nodes = NodeSet(out)
    try:
        nodes.start('recorder', 'hydro_recording.recorder_node',
                    {'output': str(out / 'bag'), 'machine': M, 'use_sim_time': True},
                    namespace='/crane2', remaps=remaps)
        start_loop(nodes, _args(duration=0.5), mi, [{'family': 'pid', 'id': 'pid'}],
                   summary_path=out / 'plant_summary.json', seed=0, n_ctrl=1, n_rec=1,
                   recorder_clock_subs=2, remote=LOCAL, prefix={}, remaps=remaps)
        nodes.wait(timeout=180)
    finally:
        nodes.stop()          # SIGINT to what still runs: the recorder drains, closes the bag
    s = json.loads((out / 'plant_summary.json').read_text())
    assert s['finished'] and s['periods'] == 500 and s['supervisor']['missed_periods'] == 0
    rec = open_recording(out / 'bag')
    assert rec.topics['/crane2/clock'].count == 500 and '/clock' not in rec.topics
    logged = [(log, stamp) for log, stamp, _ in rec.messages('/crane2/joint_states')]
    assert len(logged) == 500
    assert all(log == stamp for log, stamp in logged)    # simulation time, 0 .. 0.499 s
    assert logged[0][1] == 0 and logged[-1][1] == 499_000_000
