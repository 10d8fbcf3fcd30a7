"""The pressure-coupling drive through the ROS node graph (real processes over DDS): a speed
node on the DCM voltage beside a bench node on the pump and the brake gives the in-process
samples; speed controllers swap mid-run while the bench node keeps the pump and the brake;
one node of a speed family commands all three channels; realtime at 500 Hz."""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from hydro_recording.bag import open_recording
from hydro_scenarios.pressure_coupling_drive import compare as dc
from hydro_scenarios.runs import run_machine

MACHINE = 'pressure_coupling_drive'
SHORT = {'type': 'speed_steps', 'levels': [0, 300, 600], 'hold': 2.0, 'rise': 0.5}


def _args(duration, mode='lockstep', trajectory=SHORT):
    return SimpleNamespace(mode=mode, rate=500.0, duration=duration, seed=2, plant_params='',
                           preset='', load='', watchdog_periods=10,
                           trajectory=json.dumps(trajectory), domain_id=None)


def _command_sources(bag):
    """Per command message: (stamp ns, frame_id, channel names)."""
    out = []
    for _, _, msg in open_recording(bag).messages('/drive/command'):
        st = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        out.append((st, msg.header.frame_id, tuple(msg.name)))
    return out


def test_speed_node_beside_a_bench_node_gives_the_in_process_samples(tmp_path):
    """The comparison scenario's node-graph case, shortened: the recorded angle, DCM voltage
    and brake are the in-process ones, sample for sample (lockstep is deterministic)."""
    # 14 s of the multiple step (0 rpm for 10 s, then 300 rpm) with a 50 N m brake from 12 to
    # 13 s
    case = dc.Case('multiple_step', 50.0, brake_window=(12.0, 13.0))
    g = dc.run_case_graph(tmp_path / 'g', family='afsmc', case=case, seed=1, duration_s=14.0)
    assert g['periods'] == 7000 and g['samples'] == 7000 and g['missed_periods'] == 0
    assert g['same_as_inprocess'], g['inprocess']
    rec = dc.read_recording(tmp_path / 'g' / 'bag')
    assert np.nanmax(rec['brake_torque']) == 50.0 and np.nanmin(rec['brake_torque']) == 0.0
    assert np.ptp(rec['speed']) > 20.0            # it moved: 300 rpm = 31 rad/s
    sources = {(f, names) for _, f, names in _command_sources(tmp_path / 'g' / 'bag')}
    assert sources == {('afsmc', ('dcm_voltage',)), ('bench', ('pump', 'brake_torque'))}


def test_speed_controllers_swap_while_the_bench_node_runs_on(tmp_path):
    out = tmp_path / 'swap'
    s = run_machine(_args(6.0), out, [
        {'family': 'bench', 'id': 'bench', 'channels': ['pump', 'brake_torque']},
        {'family': 'pid', 'id': 'pid', 'channels': ['dcm_voltage']},
        {'family': 'afsmc', 'id': 'afsmc', 'channels': ['dcm_voltage'], 'activate_at': 3.0,
         'warmup': 50, 'start_delay_s': 0.01}], MACHINE, quiet=True)
    assert s['finished'] and s['periods'] == 3000
    assert s['supervisor']['missed_periods'] <= 1
    msgs = _command_sources(out / 'bag')
    # the DCM voltage: pid first, afsmc after the swap, one change
    dcm = {}
    for st, f, names in msgs:
        if 'dcm_voltage' in names:
            dcm.setdefault(st, f)        # the first answer of the stamp is the one applied
    seq = [dcm[k] for k in sorted(dcm)]
    changes = [(i, a, b) for i, (a, b) in enumerate(zip(seq, seq[1:])) if a != b]
    assert len(changes) == 1 and changes[0][1:] == ('pid', 'afsmc')
    t_swap = sorted(dcm)[changes[0][0] + 1] / 1e9
    assert 3.0 <= t_swap < 5.5
    # the bench node answered the pump and the brake every period, before and after
    bench = {st for st, f, names in msgs if f == 'bench'}
    assert len(bench) == 3000


def test_one_speed_node_commands_all_three_channels_by_default(tmp_path):
    out = tmp_path / 'one'
    s = run_machine(_args(3.0), out, [{'family': 'smc', 'id': 'smc'}], MACHINE, quiet=True)
    assert s['finished'] and s['periods'] == 1500 and s['supervisor']['missed_periods'] == 0
    rec = dc.read_recording(out / 'bag')
    assert not np.isnan(rec['pump']).any() and not np.isnan(rec['brake_torque']).any()
    assert set(np.unique(rec['pump'])) <= {0.0, 1.0}
    # the speed followed the first step (300 rpm at 2-2.5 s) to within 10 rpm by 3 s
    assert abs(rec['speed'][-1] - rec['ref_speed'][-1]) < 10 * dc.RPM


@pytest.mark.parametrize('mode', ['realtime'])
def test_realtime_at_500_hz_with_a_bench_node(tmp_path, mode):
    out = tmp_path / 'rt'
    s = run_machine(_args(2.0, mode), out, [
        {'family': 'bench', 'id': 'bench', 'channels': ['pump', 'brake_torque']},
        {'family': 'afsmc', 'id': 'afsmc', 'channels': ['dcm_voltage']}], MACHINE, quiet=True)
    assert s['finished'] and s['mode'] == 'realtime' and s['control_rate_hz'] == 500.0
    assert 0 < s['periods'] <= 1001
    rec = open_recording(out / 'bag')
    assert rec.topics['/drive/command'].count > 1000      # both nodes answer most ticks
    assert rec.topics['/drive/joint_states'].count == s['published']['/drive/joint_states']
