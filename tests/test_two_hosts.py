"""Two hosts: the plant and the recorder on one, the reference and the controller on another,
DDS between them (the scenarios' ``--remote`` option).

The two "hosts" are two network namespaces joined by a veth pair, made by the test itself
(root and iproute2 needed, else the tests are skipped saying why); for delay and loss on the
link, ``tc netem`` on that pair where the kernel has netem, else a point-to-point link
emulated in user space (``tests/link_emulator.py``: two TUN devices and a forwarding thread
with the same delay, jitter and loss). The run's traffic goes only between them (UDP only:
``--transport udp``, so that nothing takes the shared-memory path two namespaces of one
kernel would otherwise share). The scenario runs inside host A, as a user would run it on the
plant's computer; the controller side is started through the command prefix
``ip netns exec B`` (and once through ``sh -c``, which takes one command line as ssh does).
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hydro_recording.bag import open_recording
from link_emulator import EmulatedLink, netem_available

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
SCENARIO = ROOT / 'scenarios' / 'machine_tracking.py'
NS = 1_000_000_000


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(['ip', *args], capture_output=True, text=True, check=check)


class Hosts:
    """Two network namespaces ``a`` and ``b`` joined by a veth pair (``veth_a`` in ``a``), or
    with ``emulated`` by the user-space link of :mod:`link_emulator`."""

    def __init__(self, emulated: bool = False) -> None:
        tag = f'{os.getpid() % 100000}'
        self.a, self.b = f'hya{tag}', f'hyb{tag}'
        self.veth_a, self.veth_b = f'hyv{tag}a', f'hyv{tag}b'
        third = 1 + os.getpid() % 250
        self.addr_a, self.addr_b = f'10.213.{third}.1', f'10.213.{third}.2'
        self.emulated: EmulatedLink | None = None
        if emulated:
            self.emulated = EmulatedLink(self.a, self.b, self.veth_a, self.veth_b,
                                         self.addr_a, self.addr_b)

    def up(self) -> None:
        _ip('netns', 'add', self.a)
        _ip('netns', 'add', self.b)
        if self.emulated is not None:
            for ns in (self.a, self.b):
                _ip('-n', ns, 'link', 'set', 'lo', 'up')
            self.emulated.start()
            return
        _ip('link', 'add', self.veth_a, 'type', 'veth', 'peer', 'name', self.veth_b)
        _ip('link', 'set', self.veth_a, 'netns', self.a)
        _ip('link', 'set', self.veth_b, 'netns', self.b)
        _ip('-n', self.a, 'addr', 'add', f'{self.addr_a}/24', 'dev', self.veth_a)
        _ip('-n', self.b, 'addr', 'add', f'{self.addr_b}/24', 'dev', self.veth_b)
        for ns, dev in ((self.a, self.veth_a), (self.b, self.veth_b)):
            _ip('-n', ns, 'link', 'set', 'lo', 'up')
            _ip('-n', ns, 'link', 'set', dev, 'up')

    def link(self, up: bool) -> None:
        _ip('-n', self.a, 'link', 'set', self.veth_a, 'up' if up else 'down')

    def impair(self, delay_ms: float, jitter_ms: float, loss_pct: float) -> None:
        """Delay +- jitter and loss on both directions of the link: tc netem on the veth pair,
        or the emulated link's own."""
        if self.emulated is not None:
            self.emulated.impair(delay_ms / 1e3, jitter_ms / 1e3, loss_pct / 100)
            return
        for ns, dev in ((self.a, self.veth_a), (self.b, self.veth_b)):
            subprocess.run(['ip', 'netns', 'exec', ns, 'tc', 'qdisc', 'replace', 'dev', dev,
                            'root', 'netem', 'delay', f'{delay_ms}ms', f'{jitter_ms}ms',
                            'loss', f'{loss_pct}%'], check=True, capture_output=True)

    def pids(self, ns: str) -> list[int]:
        out = _ip('netns', 'pids', ns, check=False).stdout
        return [int(p) for p in out.split()]

    def down(self) -> None:
        if self.emulated is not None:
            self.emulated.stop()
        for ns in (self.a, self.b):
            for pid in self.pids(ns):
                try:
                    os.kill(pid, 9)
                except ProcessLookupError:
                    pass
            _ip('netns', 'del', ns, check=False)

    def scenario(self, out: Path, *args: str, remote: str = 'netns') -> subprocess.Popen:
        """Start the closed-loop scenario inside host A (``remote``: 'netns', 'shell' or '')."""
        cmd = ['ip', 'netns', 'exec', self.a, PY, str(SCENARIO), '--machine', 'forestry_crane',
               '--out', str(out), '--no-report' if '--report' not in args else '',
               *[a for a in args if a != '--report']]
        cmd = [c for c in cmd if c]
        if remote == 'netns':
            cmd += ['--remote', f'ip netns exec {self.b}', '--peers', self.addr_b,
                    '--transport', 'udp']
        elif remote == 'shell':
            cmd += ['--remote', f'ip netns exec {self.b} sh -c', '--remote-shell', 'yes',
                    '--peers', self.addr_b, '--transport', 'udp']
        return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True)


def _why_no_namespaces() -> str | None:
    if os.geteuid() != 0:
        return 'network namespaces need root'
    if shutil.which('ip') is None or shutil.which('tc') is None:
        return 'iproute2 (ip, tc) is not installed'
    probe = f'hyprobe{os.getpid()}'
    r = _ip('netns', 'add', probe, check=False)
    if r.returncode != 0:
        return f'cannot create a network namespace here: {r.stderr.strip()}'
    _ip('netns', 'del', probe, check=False)
    return None


def _hosts(emulated: bool):
    why = _why_no_namespaces()
    if why:
        pytest.skip(why)
    h = Hosts(emulated)
    try:
        h.up()
        yield h
    finally:
        h.down()


@pytest.fixture
def hosts():
    """Two hosts joined by a veth pair."""
    yield from _hosts(False)


@pytest.fixture
def impairable_hosts():
    """Two hosts whose link can be given delay and loss: a veth pair where the kernel has
    netem, else the emulated link."""
    yield from _hosts(not netem_available())


def finish(proc: subprocess.Popen, timeout: float = 240) -> str:
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
        raise AssertionError(f'scenario did not finish:\n{out[-3000:]}') from None
    assert proc.returncode == 0, out[-3000:]
    return out


def series(bag: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(joint-state stamps ns, boom positions, command stamps ns) of a crane recording."""
    rec = open_recording(bag)
    js = [(m.header.stamp.sec * NS + m.header.stamp.nanosec, m.position[0])
          for _, _, m in rec.messages('/crane/joint_states')]
    cmd = [m.header.stamp.sec * NS + m.header.stamp.nanosec
           for _, _, m in rec.messages('/crane/command')]
    return (np.array([s for s, _ in js]), np.array([p for _, p in js]),
            np.array(sorted(cmd)))


def commands(bag: Path) -> list[tuple[int, float]]:
    rec = open_recording(bag)
    return [(m.header.stamp.sec * NS + m.header.stamp.nanosec, m.position[0])
            for _, _, m in rec.messages('/crane/command')]


def test_lockstep_across_two_hosts_is_exact_with_and_without_netem(impairable_hosts, tmp_path):
    """The same lockstep run with every node on host A, with the controller side on host B,
    through a one-command-line prefix (as ssh), and with 2 +- 1 ms delay and 1 % loss on the
    link: the same recording, message for message."""
    hosts = impairable_hosts
    args = ('--mode', 'lockstep', '--rate', '250', '--duration', '1.5')
    runs = {'one host': tmp_path / 'local', 'two hosts': tmp_path / 'two',
            'one-line prefix': tmp_path / 'shell', 'netem': tmp_path / 'netem'}
    out = finish(hosts.scenario(runs['one host'], *args, remote=''))
    assert 'localhost only' in out
    out = finish(hosts.scenario(runs['two hosts'], *args))
    assert f'static peers {hosts.addr_b}' in out and f'ip netns exec {hosts.b}' in out
    finish(hosts.scenario(runs['one-line prefix'], *args, remote='shell'))
    hosts.impair(2, 1, 1)
    finish(hosts.scenario(runs['netem'], *args))
    base_cmd = commands(runs['one host'] / 'bag')
    base_js = series(runs['one host'] / 'bag')
    assert len(base_cmd) == 375 and np.ptp(base_js[1]) > 0.01
    for name, run in runs.items():
        s = json.loads((run / 'plant_summary.json').read_text())
        assert s['finished'] and s['periods'] == 375, name
        assert s['supervisor']['missed_periods'] == 0, name
        assert commands(run / 'bag') == base_cmd, name
        js = series(run / 'bag')
        assert np.array_equal(js[0], base_js[0]) and np.array_equal(js[1], base_js[1]), name
    # the controller really ran on host B: its process was in B's namespace (its log says it
    # attached; host A's namespace held only the scenario's own processes, now ended)
    assert 'attached to /crane' in (runs['two hosts'] / 'logs' / 'controller_smc1_sd.log'
                                    ).read_text()
    assert hosts.pids(hosts.a) == [] and hosts.pids(hosts.b) == []


def test_a_domain_in_use_on_the_other_host_is_refused(hosts, tmp_path):
    """With discovery beyond this host, a domain id a node on the other host uses is refused
    (a local lock file could not know about it)."""
    from hydro_scenarios.orchestration import reserve_domain
    dom, lock = reserve_domain()     # a domain no run of this machine holds ...
    lock.close()                     # ... released, for the scenario to try
    talker = subprocess.Popen(
        ['ip', 'netns', 'exec', hosts.b, 'env', f'ROS_DOMAIN_ID={dom}',
         'ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST', f'ROS_STATIC_PEERS={hosts.addr_a}',
         'FASTDDS_BUILTIN_TRANSPORTS=UDPv4', PY, '-c',
         'import rclpy, time\nrclpy.init()\nn = rclpy.create_node("someone_elses")\n'
         'time.sleep(60)\n'], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(2.0)
        proc = hosts.scenario(tmp_path / 'run', '--duration', '0.5', '--domain-id', str(dom))
        out, _ = proc.communicate(timeout=120)
        assert proc.returncode == 1, out
        assert f'ROS domain id {dom} is in use on the network' in out
        assert 'someone_elses' in out
        assert not (tmp_path / 'run' / 'bag').exists()     # nothing was started
    finally:
        talker.kill()
        talker.wait()


def test_link_cut_in_realtime_watchdog_recording_outage_and_resume(impairable_hosts, tmp_path):
    """Realtime at 250 Hz with 2 +- 1 ms delay and 1 % loss on the link, and the link cut for
    3 s mid-run: the plant's watchdog puts the valve neutral within its periods, the recorder on
    the plant's host records every measurement through the outage, the report shows the outage,
    the command age shows the link's delay, and once the link is back the controller resumes
    (no process restarted)."""
    hosts = impairable_hosts
    out_dir = tmp_path / 'rt'
    hosts.impair(2, 1, 1)
    proc = hosts.scenario(out_dir, '--mode', 'realtime', '--rate', '250', '--duration', '14',
                          '--watchdog-periods', '10', '--report')
    plant_log = out_dir / 'logs' / 'plant.log'
    deadline = time.monotonic() + 90
    while 'time starts' not in (plant_log.read_text() if plant_log.exists() else ''):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()[0]
        time.sleep(0.05)
    time.sleep(4.0)
    cut, _ = time.time_ns(), hosts.link(False)
    time.sleep(3.0)
    hosts.link(True)
    restored = time.time_ns()
    text = finish(proc)
    s = json.loads((out_dir / 'plant_summary.json').read_text())
    sup = s['supervisor']
    assert s['finished']
    # the watchdog tripped in the cut, within its 10 periods (40 ms) of the last command
    stamps, _, cmd = series(out_dir / 'bag')
    before = cmd[cmd < cut]
    # the plant's status (10 Hz, recorded) says the watchdog held the valve neutral through
    # the cut (the summary keeps only the first and last 20 events of each kind, so a trip
    # in the middle of a long run may not be among them)
    rec = open_recording(out_dir / 'bag')
    tripped = [dict((kv.key, kv.value) for kv in m.status[0].values)['watchdog_tripped']
               for _, _, m in rec.messages('/crane/plant/status')
               if cut + 0.3 * NS < m.header.stamp.sec * NS + m.header.stamp.nanosec
               < restored - 0.1 * NS]
    assert len(tripped) >= 20 and all(v == 'True' for v in tripped), tripped
    trips = [e['t'] * NS for e in sup['events'] if e['event'] == 'watchdog_tripped'
             and cut - 0.2 * NS < e['t'] * NS < restored]
    if trips:
        # the last command before the cut answered a measurement of period k; the valve holds
        # it until 10 periods pass without a command, then goes neutral (+ slack for the
        # period the command was applied in and the tick's own lateness)
        assert trips[0] - before[-1] <= (10 + 2 + 3) * NS / 250, (trips[0] - before[-1]) / NS
    # the recorder (host A, with the plant) kept every measurement: no gap in the stamps
    assert rec.topics['/crane/joint_states'].count == s['published']['/crane/joint_states']
    inside = stamps[(stamps > cut) & (stamps < restored)]
    assert len(inside) > 0.9 * 3.0 * 250
    # no hole in the recording beyond the plant's own late ticks (a loaded machine)
    assert np.max(np.diff(stamps)) < 1.0 * NS
    # no command crossed the cut link, and commands came again after it
    during = cmd[(cmd > cut + 0.3 * NS) & (cmd < restored - 0.1 * NS)]
    assert len(during) == 0
    after = cmd[cmd > restored + 1.0 * NS]
    assert len(after) > 0.5 * 250 * ((stamps[-1] - restored) / NS - 1.0)
    assert any(e['event'] == 'watchdog_recovered' and e['t'] * NS > restored
               for e in sup['events'])
    # the same controller process before and after: one start in its log
    log = (out_dir / 'logs' / 'controller_smc1_sd.log').read_text()
    assert log.count('attached to /crane') == 1
    # the report names the outage (about 3 s), and the delay shows in the command age
    rep = json.loads((out_dir / 'report.json').read_text())
    longest = max(rep['command_outages'], key=lambda o: o['periods'])
    assert 2.5 < longest['end'] - longest['start'] < 4.0, rep['command_outages']
    assert '## Command outages' in (out_dir / 'report.md').read_text()
    # without the link's 2 ms each way, the age is one period (4 ms) at 250 Hz
    assert s['realtime']['command_age_p50_s'] > 5e-3, s['realtime']
    assert 'command age' in (out_dir / 'report.md').read_text()
    assert 'RMSE' in text
    assert hosts.pids(hosts.a) == [] and hosts.pids(hosts.b) == []
