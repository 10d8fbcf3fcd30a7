#!/usr/bin/env python3
"""Fault injection with figures: killed nodes, back-to-back runs, damaged recordings and bad
parameter files, and one summary of cases tried, survived and data lost.

Sections (``--sections``, default all):

* ``kill``: the crane's closed loop (``scenarios/machine_tracking.py``, realtime at 500 Hz,
  recorder on) with one node killed by SIGKILL at a random instant of the run (plant,
  controller, reference, recorder; ``--runs`` runs each, default 20, instants drawn from
  ``--seed``). A run survives when: the scenario exits 1 naming the killed node (or 0 when the
  run had ended before the kill landed), no process of the run is left, every message the
  recording holds reads back (a killed recorder's file up to its last flush; the others'
  with ``metadata.yaml``), the plant's summary is written (unless the plant was the one
  killed), a killed controller let the watchdog put the valve neutral before the plant was
  stopped, and no DDS shared-memory segment of the run is left behind. Data lost: per run,
  the measurements the plant published that the recording lacks (a killed recorder loses
  what it had not flushed yet).
* ``back_to_back``: ``--back-to-back`` short lockstep runs one after another (default 100):
  each must exit 0 and leave no process and no shared-memory segment.
* ``recordings``: one good recording, damaged: truncated at every chunk boundary and in the
  middle of chunks, a zero-length file, a wrong storage identifier, no ``metadata.yaml``, an
  empty folder, another machine's topics, NaN samples. ``hydro-inspect bag info`` and
  ``hydro-identify validate`` run on each: survived = exit 0 (what is readable is used), or
  exit 1/2 with a message and never a Python traceback.
* ``params``: the plant node started with bad parameter files (negative masses or bulk
  modulus, non-numeric values, wrong units, NaN, an unknown key, not YAML, no such file):
  survived = exit 2 with a one-line message naming the problem, before the node joins the
  graph, no traceback. A file that leaves keys or a section out is not bad: every file entry
  has a documented default (the machine's parameter spec), so such a file is accepted and
  the node starts (checked too).
* ``commands``: the crane's lockstep closed loop (10 s, recorder on, in this process) with a
  rogue publisher beside the controller (``rogue_commands.py``) answering every 10th
  measurement with one kind of bad command: NaN, inf, a wrong number of values, an unknown
  channel, a stale stamp, a future stamp, bytes that are no JointState; and two controllers
  answering every period at once (the same law started twice; two different laws). Survived
  = the plant finishes, its state stays finite, the healthy controller's tracking RMSE stays
  within 3x (+ 1 mrad) of the run without the faults (nothing bad was integrated; not asked of
  two different laws, which alternate), at least 90 % of what the rogue sent reached the plant
  (the last ones may come after its end) and its summary counts them (the kind's counter, or
  late commands for those after their period), no period of the two controllers was missed,
  the recording holds every measurement, no process or shared-memory segment is left.

Exit codes: 0 every case survived, 1 some case did not (the summary says which), 2 bad
arguments.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PY = sys.executable
SCENARIO = ROOT / 'scenarios' / 'machine_tracking.py'
BIN = Path(PY).parent
NODES = ('plant', 'controller_smc1_sd', 'reference', 'recorder')
MACHINE = 'forestry_crane'


def own_processes(out: Path) -> list[int]:
    """PIDs of live processes of the run in ``out`` (their command lines name its files)."""
    r = subprocess.run(['pgrep', '-f', str(out)], capture_output=True, text=True)
    return [int(p) for p in r.stdout.split() if int(p) != os.getpid()]


def reap(out: Path) -> list[str]:
    """Problems of a finished run: processes of it still running (killed here)."""
    left = own_processes(out)
    for pid in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return [f'{len(left)} process(es) left running'] if left else []


def zombies() -> set[str]:
    from hydro_scenarios.shm import zombie_segments
    return {str(p) for p in zombie_segments()}


def read_all(bag: Path) -> tuple[int, str]:
    """(messages read, error) of every message of a recording."""
    from hydro_recording.bag import open_recording
    try:
        rec = open_recording(bag)
        n = sum(1 for _ in rec.raw_messages())
        return n, ''
    except Exception as exc:  # noqa: BLE001 -- any error is a finding, reported
        return 0, f'{type(exc).__name__}: {exc}'


def scenario(out: Path, *args: str) -> subprocess.Popen:
    cmd = [PY, str(SCENARIO), '--machine', MACHINE, '--no-report', '--out', str(out), *args]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_started(proc: subprocess.Popen, out: Path, timeout: float = 90.0) -> bool:
    log = out / 'logs' / 'plant.log'
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            return False
        if log.exists() and 'time starts' in log.read_text(errors='replace'):
            return True
        time.sleep(0.05)
    return False


def kill_case(tmp: Path, node: str, i: int, rng: random.Random) -> dict:
    out = tmp / f'kill-{node}-{i}'
    before = zombies()
    duration = 4.0
    proc = scenario(out, '--mode', 'realtime', '--rate', '500', '--duration', f'{duration:g}')
    r: dict = {'case': f'kill {node.split("_")[0]}', 'run': i, 'problems': []}
    if not wait_started(proc, out):
        proc.kill()
        _, err = proc.communicate()
        r['problems'].append(f'the run did not start: {err.strip()[-300:]}')
        return r
    delay = rng.uniform(0.0, duration - 0.5)
    time.sleep(delay)
    pids = [p for p in own_processes(out)
            if _cmdline(p).find(f'params/{node}.yaml') >= 0]
    killed_at = time.time()
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    r['killed_after_s'] = round(delay, 3)
    try:
        _, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
        r['problems'].append('the scenario did not exit within 120 s')
    r['exit'] = proc.returncode
    if proc.returncode == 0:
        r['ended_before_kill'] = True
    elif proc.returncode != 1 or node not in err:
        r['problems'].append(f'exit {proc.returncode}, message {err.strip()[-200:]!r}')
    if 'Traceback' in err:
        r['problems'].append('a traceback on stderr')
    time.sleep(0.5)
    r['problems'] += reap(out)
    n, error = read_all(out / 'bag')
    r['recorded'] = n
    if error:
        r['problems'].append(f'recording unreadable: {error}')
    if node != 'recorder' and not (out / 'bag' / 'metadata.yaml').exists():
        r['problems'].append('no metadata.yaml although the recorder was not killed')
    summary = out / 'plant_summary.json'
    if node != 'plant':
        if not summary.exists():
            r['problems'].append('no plant summary')
        else:
            s = json.loads(summary.read_text())
            pub = s.get('published', {}).get('/crane/joint_states', 0)
            from hydro_recording.bag import open_recording
            try:
                got = open_recording(out / 'bag').topics['/crane/joint_states'].count
            except Exception:  # noqa: BLE001
                got = 0
            r['lost'] = max(0, pub - got)
            if node.startswith('controller') and not r.get('ended_before_kill'):
                # safe: the watchdog put the valve neutral, or the plant itself was stopped
                # (by the scenario, which saw the controller die) before it had integrated
                # the watchdog's periods with the last command held: counted in the plant's
                # ticks after the kill (its joint states; late ticks make a period longer)
                trips = [e for e in s['supervisor']['events']
                         if e['event'] == 'watchdog_tripped' and e['t'] >= killed_at - 0.1]
                ticks = ticks_after(out / 'bag', killed_at)
                r['plant_ticks_after_kill'] = ticks
                if not trips and ticks > int(s.get('watchdog_periods', 10)) + 1:
                    r['problems'].append('the valve was not put neutral: no watchdog trip in '
                                         f'the {ticks} ticks the plant ran after the kill')
    leaked = zombies() - before
    r['leaked_segments'] = len([p for p in leaked if p.endswith(('_el', '_sl'))])
    if r['leaked_segments']:
        r['problems'].append(f"{r['leaked_segments']} shared-memory segment(s) left")
    shutil.rmtree(out, ignore_errors=True)
    return r


def ticks_after(bag: Path, t_s: float) -> int:
    """Joint states of a realtime recording stamped after wall-clock time ``t_s``."""
    from hydro_msgs_py import cdr
    from hydro_recording.bag import open_recording
    try:
        rec = open_recording(bag)
        return sum(1 for m in rec.raw_messages('/crane/joint_states')
                   if cdr.decode_joint_state(m.data).stamp_ns > t_s * 1e9)
    except Exception:  # noqa: BLE001 -- an unreadable recording is reported by read_all
        return 0


def _cmdline(pid: int) -> str:
    try:
        return Path(f'/proc/{pid}/cmdline').read_bytes().replace(b'\0', b' ').decode()
    except OSError:
        return ''


def back_to_back(tmp: Path, n: int) -> list[dict]:
    rows = []
    for i in range(n):
        out = tmp / f'b2b-{i}'
        before = zombies()
        proc = scenario(out, '--duration', '0.2')
        _, err = proc.communicate(timeout=180)
        r: dict = {'case': 'back-to-back run', 'run': i, 'problems': []}
        if proc.returncode != 0:
            r['problems'].append(f'exit {proc.returncode}: {err.strip()[-200:]}')
        time.sleep(0.2)
        r['problems'] += reap(out)
        leaked = [p for p in zombies() - before if p.endswith(('_el', '_sl'))]
        if leaked:
            r['problems'].append(f'{len(leaked)} shared-memory segment(s) left')
        shutil.rmtree(out, ignore_errors=True)
        rows.append(r)
        if (i + 1) % 10 == 0:
            print(f'fault_injection: back-to-back {i + 1}/{n}', file=sys.stderr, flush=True)
    return rows


def _chunk_offsets(mcap_file: Path) -> list[int]:
    from mcap.reader import make_reader
    with open(mcap_file, 'rb') as f:
        summary = make_reader(f).get_summary()
    if summary is None:
        return []
    return sorted(ci.chunk_start_offset for ci in summary.chunk_indexes)


def _damaged(good: Path, tmp: Path) -> list[tuple[str, Path, str]]:
    """(name, run folder, model) of each damaged copy of the good run folder."""
    out = []

    def copy(name: str) -> Path:
        d = tmp / 'damaged' / name
        shutil.copytree(good, d)
        return d
    mcap_name = next((good / 'bag').glob('*.mcap')).name
    offsets = _chunk_offsets(good / 'bag' / mcap_name)
    size = (good / 'bag' / mcap_name).stat().st_size
    cuts = [(f'truncated at chunk {k} ({o} B)', o) for k, o in enumerate(offsets)]
    if len(offsets) > 1:
        cuts += [(f'truncated inside chunk {k}', (offsets[k] + offsets[k + 1]) // 2)
                 for k in sorted({0, len(offsets) // 2, len(offsets) - 2})]
    cuts.append(('truncated before the summary', offsets[-1] + (size - offsets[-1]) // 2
                 if offsets else size // 2))
    for name, at in cuts:
        d = copy(name.replace(' ', '_').replace('(', '').replace(')', ''))
        with open(d / 'bag' / mcap_name, 'r+b') as f:
            f.truncate(at)
        out.append((name, d, MACHINE))
    d = copy('zero_length')
    (d / 'bag' / mcap_name).write_bytes(b'')
    out.append(('zero-length file', d, MACHINE))
    d = copy('wrong_storage')
    meta = d / 'bag' / 'metadata.yaml'
    meta.write_text(meta.read_text().replace('storage_identifier: mcap',
                                             'storage_identifier: sqlite3'))
    out.append(('wrong storage identifier (sqlite3)', d, MACHINE))
    d = copy('no_metadata')
    (d / 'bag' / 'metadata.yaml').unlink()
    out.append(('no metadata.yaml', d, MACHINE))
    d = tmp / 'damaged' / 'empty'
    (d / 'bag').mkdir(parents=True)
    out.append(('empty folder', d, MACHINE))
    out.append(("another machine's topics (pneumatic model)", good, 'pneumatic_cylinder'))
    d = tmp / 'damaged' / 'nan_samples'
    _with_nans(good, d)
    out.append(('NaN samples (joint states and a pressure, 0.2 s)', d, MACHINE))
    return out


def _with_nans(good: Path, dest: Path) -> None:
    """A copy of the good run whose joint positions and chamber A pressure are NaN for 0.2 s
    in the middle (written with the project's rosbag2 writer)."""
    from hydro_recording.bag import open_recording
    from hydro_recording.recorder_node import Rosbag2McapWriter
    from hydro_msgs_py import cdr
    rec = open_recording(good / 'bag')
    dest.mkdir(parents=True)
    for extra in ('plant_summary.json',):
        if (good / extra).exists():
            shutil.copy(good / extra, dest / extra)
    w = Rosbag2McapWriter(dest / 'bag')
    ids = {}
    for name, info in rec.topics.items():
        ids[name] = w.add_topic(name, info.type,
                                offered_qos_profiles=info.offered_qos_profiles)
    start = rec.start_ns or 0
    end = rec.end_ns or start
    lo, hi = start + (end - start) // 2, start + (end - start) // 2 + 200_000_000
    for m in rec.raw_messages():
        data = m.data
        if lo <= m.log_time_ns <= hi and m.topic == '/crane/joint_states':
            js = cdr.decode_joint_state(data)
            data = cdr.JointStateEncoder(js.frame_id, js.name).encode(
                js.stamp_ns, [math.nan] * len(js.position), js.velocity, js.effort)
        elif lo <= m.log_time_ns <= hi and m.topic == '/crane/pressure/chamber_a':
            fp = cdr.decode_fluid_pressure(data)
            data = cdr.FluidPressureEncoder(fp.frame_id).encode(fp.stamp_ns, math.nan)
        w.write(ids[m.topic], m.log_time_ns, data)
    w.close()


def recordings(tmp: Path) -> list[dict]:
    good = tmp / 'good'
    proc = scenario(good, '--duration', '2')
    _, err = proc.communicate(timeout=300)
    if proc.returncode != 0:
        return [{'case': 'damaged recording', 'run': 'good run', 'problems':
                 [f'the good run failed: {err.strip()[-300:]}']}]
    from hydro_msgs_py import plugins
    params = str(plugins.machine(MACHINE).packaged_params_file())
    rows = []
    for name, run, model in _damaged(good, tmp):
        for tool, cmd in (
                ('hydro-inspect bag info', [str(BIN / 'hydro-inspect'), 'bag', 'info',
                                            str(run / 'bag')]),
                ('hydro-identify validate',
                 [str(BIN / 'hydro-identify'), 'validate', '--recording', str(run / 'bag'),
                  '--model', model, '--params', params if model == MACHINE else
                  str(plugins.machine(model).packaged_params_file()),
                  '--out', str(tmp / 'validate' / f'{run.name}-{model}')])):
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
            r: dict = {'case': f'damaged recording: {tool}', 'run': name, 'exit': p.returncode,
                       'problems': [],
                       'message': (p.stderr.strip().splitlines() or [''])[-1][:160]}
            if 'Traceback' in p.stderr or 'Traceback' in p.stdout:
                r['problems'].append('a Python traceback')
            if p.returncode not in (0, 1, 2):
                r['problems'].append(f'exit {p.returncode}')
            if p.returncode != 0 and not p.stderr.strip():
                r['problems'].append('failed without a message')
            rows.append(r)
    return rows


def _plant_with(path: Path) -> subprocess.CompletedProcess:
    """The plant node alone with the parameter file ``path`` (no graph: a file it accepts
    makes it wait ``start_timeout`` = 2 s for one and exit 3)."""
    cmd = [PY, '-m', 'hydro_plants.plant_node', '--ros-args', '-p', f'machine:={MACHINE}',
           '-p', f'params_file:={path}', '-p', 'duration:=1.0', '-p', 'start_timeout:=2.0',
           '-p', 'min_state_subscribers:=1']
    from hydro_scenarios.orchestration import reserve_domain
    domain, lock = reserve_domain()
    try:
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                   ROS_DOMAIN_ID=str(domain))
        return subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env)
    finally:
        lock.close()


def bad_params(tmp: Path) -> list[dict]:
    from hydro_msgs_py import plugins
    good = yaml.safe_load(plugins.machine(MACHINE).packaged_params_file().read_text())
    cases: list[tuple[str, str | None]] = []

    def variant(name: str, change) -> None:
        d = json.loads(json.dumps(good))
        change(d)
        cases.append((name, yaml.safe_dump(d)))
    variant('negative mass (links.m2 = -250)', lambda d: d['links'].__setitem__('m2', -250.0))
    variant('negative bulk modulus', lambda d: d['hydraulics'].__setitem__('bulk_modulus',
                                                                          -1.2e9))
    variant('non-numeric value (supply_pressure = "high")',
            lambda d: d['hydraulics'].__setitem__('supply_pressure', 'high'))
    variant('wrong units (supply_pressure = "200 bar")',
            lambda d: d['hydraulics'].__setitem__('supply_pressure', '200 bar'))
    variant('NaN value (cylinder.piston_area)',
            lambda d: d['cylinder'].__setitem__('piston_area', float('nan')))
    variant('unknown key (hydraulics.bulk_modulos)',
            lambda d: d['hydraulics'].__setitem__('bulk_modulos', 1e9))
    cases.append(('not YAML', 'hydraulics: [1, 2\n  : {'))
    cases.append(('no such file', None))
    # a file entry the file leaves out takes its documented default (the parameter spec of
    # each machine): such a file is accepted and the node starts
    accepted: list[tuple[str, str]] = []
    d = json.loads(json.dumps(good))
    d['hydraulics'].pop('bulk_modulus')
    accepted.append(('missing key (hydraulics.bulk_modulus): its default', yaml.safe_dump(d)))
    d = json.loads(json.dumps(good))
    d.pop('cylinder')
    accepted.append(('missing section (cylinder): its defaults', yaml.safe_dump(d)))
    rows = []
    for i, (name, text) in enumerate(accepted):
        path = tmp / 'params' / f'partial{i}.yaml'
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        p = _plant_with(path)
        r: dict = {'case': 'partial parameter file (documented defaults)', 'run': name,
                   'exit': p.returncode, 'problems': [],
                   'message': (p.stderr.strip().splitlines() or [''])[-1][:200]}
        # no graph here: a file it accepts makes the plant wait for one, then exit 3
        if p.returncode != 3 or 'waiting for the graph' not in p.stdout + p.stderr:
            r['problems'].append(f'exit {p.returncode}: the file was not accepted')
        if 'Traceback' in p.stderr:
            r['problems'].append('a Python traceback')
        rows.append(r)
    for i, (name, text) in enumerate(cases):
        path = tmp / 'params' / f'bad{i}.yaml'
        path.parent.mkdir(parents=True, exist_ok=True)
        if text is not None:
            path.write_text(text)
        t0 = time.perf_counter()
        p = _plant_with(path)
        wall = time.perf_counter() - t0
        err = p.stderr.strip()
        r: dict = {'case': 'bad parameter file', 'run': name, 'exit': p.returncode,
                   'problems': [], 'message': (err.splitlines() or [''])[-1][:200],
                   'wall_s': round(wall, 2)}
        if p.returncode != 2:
            r['problems'].append(f'exit {p.returncode} (expected 2)')
        if 'Traceback' in p.stderr:
            r['problems'].append('a Python traceback')
        if 'waiting for the graph' in p.stdout + p.stderr:
            r['problems'].append('the node joined the graph before refusing the file')
        rows.append(r)
    return rows


ROGUE = HERE / 'rogue_commands.py'
# the plant's counter of each kind of bad command in lockstep (one that arrives after its
# period is done is a late command whatever else is wrong with it; a non-finite value after
# the controller's answer is a duplicate, before it the controller's answer is)
COUNTERS = {
    'nan': ('rejected_nonfinite', 'duplicate_commands', 'late_commands'),
    'inf': ('rejected_nonfinite', 'duplicate_commands', 'late_commands'),
    'length': ('wrong_length', 'late_commands'),
    'names': ('wrong_length', 'late_commands'),
    'stale': ('late_commands',),
    'future': ('stale',),
    'garbage': ('malformed_commands',),
}


def _counter(s: dict, name: str) -> int:
    return int(s['supervisor'][name] if name in s['supervisor'] else s[name])


def _closed_loop(out: Path, controllers: list[dict], on_progress=None) -> tuple[dict, dict]:
    """A 10 s lockstep crane run (recorder on) in this process: (plant summary, report); the
    rogue publisher, started once the run is under way, needs a few seconds to join."""
    from types import SimpleNamespace

    from hydro_scenarios.run_report import write_run_report
    from hydro_scenarios.runs import run_machine
    args = SimpleNamespace(mode='lockstep', rate=1000.0, duration=10.0, seed=0, plant_params='',
                           preset='nominal', load='', watchdog_periods=10, trajectory='',
                           domain_id=None)
    s = run_machine(args, out, controllers, MACHINE, quiet=True, on_progress=on_progress)
    rep = write_run_report(out, {'title': out.name}, MACHINE, plots=False)
    return s, rep


def _lost(s: dict, rep: dict) -> int:
    """Measurements the plant published that the recording lacks."""
    recorded = rep['recording']['messages']
    return sum(max(0, n - recorded.get(t, 0)) for t, n in s['published'].items())


def _command_problems(s: dict, rep: dict, clean_rmse: float | None) -> list[str]:
    """What a run with bad commands beside its controller must not show (``clean_rmse``: the
    tracking RMSE it must stay near, None: only that the boom stays in its range)."""
    problems = []
    if not s['finished']:
        problems.append(f"the plant did not finish: {s['failure']}")
    if not all(math.isfinite(v) for v in s['final_state'].values()):
        problems.append(f"non-finite plant state {s['final_state']}")
    rmse = rep['metrics']['rmse']
    if rmse is None or not math.isfinite(rmse):
        problems.append(f'tracking RMSE {rmse}')
    elif clean_rmse is not None and rmse > 3 * clean_rmse + 1e-3:
        # the healthy controller still tracks: nothing bad was integrated
        problems.append(f'tracking RMSE {rmse:.5f} against {clean_rmse:.5f} without the faults')
    return problems


def bad_commands(tmp: Path) -> list[dict]:
    """Malformed commands beside a healthy controller, and two controllers at once."""
    from hydro_scenarios.orchestration import ScenarioError
    rows = []
    ctrl = [{'family': 'smc1_sd', 'id': 'smc1_sd'}]
    s, rep = _closed_loop(tmp / 'cmd-clean', ctrl)
    clean = rep['metrics']['rmse']
    for kind in COUNTERS:
        out = tmp / f'cmd-{kind}'
        before = zombies()
        r: dict = {'case': 'bad commands', 'run': kind, 'problems': []}

        def start_rogue(nodes, t, kind=kind):
            if not any(c.name == 'rogue' for c in nodes.children):
                nodes.start_cmd('rogue', [PY, str(ROGUE), '--machine', MACHINE,
                                          '--kind', kind])
        try:
            s, rep = _closed_loop(out, ctrl, start_rogue)
        except ScenarioError as exc:
            r['problems'].append(f'the run failed: {str(exc)[:300]}')
            rows.append(r)
            continue
        lines = (out / 'logs' / 'rogue.log').read_text(errors='replace').strip().splitlines()
        sent = json.loads(lines[-1])['sent'] if lines and lines[-1].startswith('{') else 0
        # what the plant took from the rogue (garbage has no sender: its counter)
        got = (s['malformed_commands'] if kind == 'garbage'
               else s['controllers'].get('rogue', {}).get('count', 0))
        counters = {c: _counter(s, c) for c in COUNTERS[kind]}
        r['problems'] += _command_problems(s, rep, clean)
        if sent == 0:
            r['problems'].append('the rogue publisher sent nothing')
        elif not 0.9 * sent <= got <= sent:
            # the last few may reach the plant after its end
            r['problems'].append(f'{sent} {kind} commands sent, {got} reached the plant')
        elif not sum(counters.values()):
            r['problems'].append(f'{sent} {kind} commands sent, none counted: {counters}')
        r['lost'] = _lost(s, rep)
        if r['lost']:
            r['problems'].append(f"{r['lost']} measurements missing from the recording")
        r['problems'] += reap(out)
        if [p for p in zombies() - before if p.endswith(('_el', '_sl'))]:
            r['problems'].append('shared-memory segments left')
        shown = ', '.join(f'{c} {n}' for c, n in counters.items())
        r['message'] = (f"{kind}: {sent} sent, {got} reached the plant ({shown}), RMSE "
                        f"{1e3 * rep['metrics']['rmse']:.3f} mrad (clean {1e3 * clean:.3f})")
        rows.append(r)
        print(f"fault_injection: bad commands {kind}: "
              f"{'survived' if not r['problems'] else '; '.join(r['problems'])}",
              file=sys.stderr, flush=True)
    # two controllers answering every period at once (no claim between them): the plant
    # takes the first answer of each stamp, counts the other as a duplicate, misses nothing.
    # The same law twice (a controller started twice) tracks as one; two different laws
    # alternate, so only the safe state is asked of them
    for name, second, ref_rmse in (('two controllers, same law', 'smc1_sd', clean),
                                   ('two controllers, two laws', 'pid', None)):
        out = tmp / f'cmd-{second}'
        r = {'case': 'bad commands', 'run': name, 'problems': []}
        try:
            s, rep = _closed_loop(out, ctrl + [{'family': second, 'id': f'{second}_2'}])
            r['problems'] += _command_problems(s, rep, ref_rmse)
            if set(s['controllers']) != {'smc1_sd', f'{second}_2'}:
                r['problems'].append(f"commands seen from {sorted(s['controllers'])}")
            if s['supervisor']['missed_periods']:
                r['problems'].append(f"{s['supervisor']['missed_periods']} missed periods")
            r['lost'] = _lost(s, rep)
            answers = ', '.join(f"{c} {v['count']}" for c, v in sorted(s['controllers'].items()))
            r['message'] = (f"{name}: answers {answers}, {s['duplicate_commands']} "
                            f"duplicates, of {s['periods']} periods, RMSE "
                            f"{1e3 * rep['metrics']['rmse']:.3f} mrad")
        except ScenarioError as exc:
            r['problems'].append(f'the run failed: {str(exc)[:300]}')
        r['problems'] += reap(out)
        rows.append(r)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    sections = ('kill', 'back_to_back', 'recordings', 'params', 'commands')
    ap.add_argument('--sections', nargs='+', choices=sections, default=list(sections))
    ap.add_argument('--runs', type=int, default=20, help='kill runs per node (default 20)')
    ap.add_argument('--nodes', nargs='+', choices=NODES, default=list(NODES))
    ap.add_argument('--back-to-back', type=int, default=100,
                    help='back-to-back runs (default 100)')
    ap.add_argument('--seed', type=int, default=1, help='seed of the kill instants')
    ap.add_argument('--json', default='', help='write every case here')
    args = ap.parse_args(argv)
    from hydro_recording.errors import TruncatedRecordingWarning
    # a killed recorder's file is truncated by design here: its readable part is counted
    warnings.simplefilter('ignore', TruncatedRecordingWarning)
    rng = random.Random(args.seed)
    rows: list[dict] = []
    with tempfile.TemporaryDirectory(prefix='hydro-faults-') as tmpdir:
        tmp = Path(tmpdir)
        if 'params' in args.sections:
            rows += bad_params(tmp)
        if 'recordings' in args.sections:
            rows += recordings(tmp)
        if 'commands' in args.sections:
            rows += bad_commands(tmp)
        if 'kill' in args.sections:
            for node in args.nodes:
                for i in range(args.runs):
                    r = kill_case(tmp, node, i, rng)
                    rows.append(r)
                    print(f"fault_injection: {r['case']} run {i}: "
                          f"{'survived' if not r['problems'] else '; '.join(r['problems'])}",
                          file=sys.stderr, flush=True)
        if 'back_to_back' in args.sections:
            rows += back_to_back(tmp, args.back_to_back)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1, default=str))
    print('| case | tried | survived | data lost |')
    print('|---|---|---|---|')
    order: list[str] = []
    for r in rows:
        if r['case'] not in order:
            order.append(r['case'])
    for case in order:
        rs = [r for r in rows if r['case'] == case]
        ok = sum(1 for r in rs if not r['problems'])
        lost = [r['lost'] for r in rs if 'lost' in r]
        lost_text = (f"{sum(lost)} measurements in {sum(1 for x in lost if x)} of {len(lost)} "
                     'runs' if lost else '-')
        print(f'| {case} | {len(rs)} | {ok} | {lost_text} |')
    failed = [r for r in rows if r['problems']]
    for r in failed:
        print(f"not survived: {r['case']} / {r['run']}: {'; '.join(r['problems'])}")
    for r in rows:
        if r.get('message') and not r['problems']:
            code = f"exit {r['exit']}: " if 'exit' in r else ''
            print(f"  {r['case']} / {r['run']}: {code}{r['message']}")
    print(f'\n{len(rows) - len(failed)} of {len(rows)} cases survived')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
