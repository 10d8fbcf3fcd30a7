"""The node set of one closed-loop run of any installed machine (:func:`run_machine`), and the
command-line arguments its scenario scripts share (:func:`add_common_args`).

Starts recorder, plant, reference and controller(s) as separate processes (see
:mod:`hydro_scenarios.orchestration`), waits for the plant to finish (it waits until its
subscribers have acknowledged its last messages), stops the recorder first so that it drains
what the controllers and the reference still hold for it, then the rest; the scenario then
writes the run report (``report.json``, ``report.md``, plots) from the recording.
"""
from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from hydro_scenarios.orchestration import (DISCOVERY_RANGES, LOCAL, TRANSPORTS, Discovery, Host,
                                           NodeSet, ScenarioError, install_signal_handlers)


def default_run_dir(kind: str) -> Path:
    return Path('runs') / f'{datetime.now():%Y%m%d-%H%M%S}-{kind}'


DURATION_HELP = ('length of the run in seconds: simulated seconds in lockstep, wall-clock '
                 'seconds from the moment time starts in realtime')


def positive_seconds(text: str) -> float:
    """argparse type of --duration: a finite number of seconds > 0 (a scenario run ends)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number of seconds: {text!r}') from None
    if not (value > 0 and value < float('inf')):
        raise argparse.ArgumentTypeError(f'must be > 0 s, not {text}')
    return value


def add_common_args(ap: argparse.ArgumentParser, machine: str) -> None:
    """The arguments every closed-loop scenario of ``machine`` takes, with the machine's
    defaults (its plug-in's control rate and ``scenario`` defaults: ``duration``,
    ``preset``, ``preset_help``)."""
    from hydro_msgs_py.plugins import machine as _machine
    plugin = _machine(machine)
    sc = plugin.scenario
    duration = float(sc.get('duration', 10.0))
    rate = plugin.interface.control_rate
    ap.add_argument('--duration', type=positive_seconds, default=duration,
                    help=DURATION_HELP + f' (default {duration:g})')
    ap.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep',
                    help='lockstep: plant owns time, deterministic (default); realtime: '
                         'wall-clock loop at the control rate')
    ap.add_argument('--rate', type=float, default=rate,
                    help=f'control rate in Hz (default {rate:g})')
    ap.add_argument('--seed', type=int, default=0, help='sensor-noise seed (default 0)')
    ap.add_argument('--preset', default=sc.get('preset', ''),
                    help=sc.get('preset_help', 'plant configuration preset of the parameter '
                                               'file (default: as written)').replace('%', '%%'))
    ap.add_argument('--plant-params', default='',
                    help=f'plant parameter file (default: the packaged '
                         f'{plugin.packaged_params_file().name})')
    ap.add_argument('--load', default='',
                    help="external load on the joint, e.g. 'step:torque=-3000,start=4' or "
                         "'sine:amplitude=500,frequency=1' (N m or N, s, Hz)")
    ap.add_argument('--trajectory', default='',
                    help="trajectory spec (YAML/JSON text or file); default: the machine's "
                         'manoeuvre')
    ap.add_argument('--watchdog-periods', type=int, default=10,
                    help='periods without a valid command before the valve goes neutral')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS domain id (default: a free one reserved for this run; with '
                         'discovery beyond this host, one no node answers on)')
    ap.add_argument('--out', type=Path, default=None,
                    help='run folder (default runs/<date>-<kind>); must not exist or be empty')
    add_host_args(ap)


HOST_ARGS = ('remote', 'remote_python', 'remote_shell', 'discovery', 'peers', 'transport',
             'node_prefix')
ROLES = ('recorder', 'plant', 'reference', 'controller')


def host_args(args) -> dict:
    """The values of :func:`add_host_args`' arguments in ``args`` (to pass them on)."""
    return {k: getattr(args, k) for k in HOST_ARGS if hasattr(args, k)}


def add_host_args(ap: argparse.ArgumentParser) -> None:
    """Where the nodes run and how they discover each other (see README, "Two hosts")."""
    g = ap.add_argument_group('hosts and discovery')
    g.add_argument('--remote', default='', metavar='PREFIX',
                   help="run the reference and the controller(s) through this command prefix, "
                        "on another host: e.g. 'ssh -tt user@hostB' (another computer) or "
                        "'ip netns exec B' (another network namespace); the plant and the "
                        "recorder stay here. Needs --peers or --discovery subnet")
    g.add_argument('--remote-python', default='', metavar='PATH',
                   help="the Python of hydro's environment on the remote host (default: the "
                        'same path as here)')
    g.add_argument('--remote-shell', choices=('auto', 'yes', 'no'), default='auto',
                   help='whether the prefix takes one command line, as ssh does (the node '
                        "command, its environment and parameter file then travel quoted in "
                        "it); auto: yes when the prefix starts with ssh")
    g.add_argument('--discovery', choices=DISCOVERY_RANGES, default='localhost',
                   help='DDS discovery range: localhost (this host only, default) or subnet '
                        '(multicast on the attached networks)')
    g.add_argument('--peers', default='', metavar='ADDR[,ADDR]',
                   help='static discovery peers, addresses or host names of the other hosts '
                        '(ROS_STATIC_PEERS; unicast, no multicast needed)')
    g.add_argument('--node-prefix', action='append', default=[], metavar='ROLE=PREFIX',
                   help="run the nodes of ROLE (recorder, plant, reference, controller) through "
                        "PREFIX on their host, e.g. plant='chrt -f 50 taskset -c 1' (realtime "
                        'priority, a core of its own; see README "Speed"); repeatable')
    g.add_argument('--transport', choices=TRANSPORTS, default='default',
                   help="DDS transport: default (shared memory on one host, UDP between "
                        "hosts) or udp (UDP only: for network namespaces of one computer)")


def discovery_of(args) -> Discovery:
    """The run's discovery settings from the arguments of :func:`add_host_args` (defaults when
    a script has none of them)."""
    peers = tuple(p.strip() for p in getattr(args, 'peers', '').replace(';', ',').split(',')
                  if p.strip())
    try:
        return Discovery(getattr(args, 'discovery', 'localhost'), peers,
                         getattr(args, 'transport', 'default'))
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None


def node_prefixes(args) -> dict[str, tuple[str, ...]]:
    """``--node-prefix ROLE=PREFIX`` values by role."""
    out: dict[str, tuple[str, ...]] = {}
    for item in getattr(args, 'node_prefix', None) or []:
        role, sep, prefix = item.partition('=')
        role = role.strip()
        if not sep or role not in ROLES or not prefix.strip():
            raise ScenarioError(f'--node-prefix {item!r}: expected ROLE=PREFIX with ROLE one of '
                                f'{", ".join(ROLES)}')
        out[role] = tuple(shlex.split(prefix))
    return out


def remote_host(args, discovery: Discovery) -> Host:
    """The host of the reference and the controllers (``--remote``), or this one."""
    prefix = getattr(args, 'remote', '')
    if not prefix:
        return LOCAL
    if not discovery.beyond_localhost:
        raise ScenarioError('--remote needs discovery beyond this host: --peers ADDRESS (of '
                            'the other host) or --discovery subnet')
    shell = {'auto': None, 'yes': True, 'no': False}[getattr(args, 'remote_shell', 'auto')]
    try:
        return Host.from_prefix(prefix, python=getattr(args, 'remote_python', ''),
                                shell=shell)
    except ValueError as exc:
        raise ScenarioError(f'--remote: {exc}') from None


def prepare_out(out: Path | None, kind: str) -> Path:
    out = out or default_run_dir(kind)
    if out.exists() and any(out.iterdir()):
        raise ScenarioError(f'run folder {out} exists and is not empty; choose another --out')
    out.mkdir(parents=True, exist_ok=True)
    return out


def stop_first(child, timeout: float = 15.0) -> None:
    """SIGINT one child of a node set and wait for it to exit (its exit is expected)."""
    if child.proc.poll() is not None:
        return
    child.may_exit = True
    try:
        os.killpg(child.proc.pid, signal.SIGINT)
        child.proc.wait(timeout=timeout)
    except (ProcessLookupError, PermissionError, subprocess.TimeoutExpired):
        pass


def controller_params(args, family: str, controller_id: str, params_file: str = '',
                      activate_at: float = -1.0, warmup: int = 0, *, machine: str,
                      channels: list[str] | None = None) -> dict:
    """The ROS parameters of one controller node (``channels``: the command channels it
    commands; None = every channel of the machine)."""
    # no use_sim_time for controllers and the reference: they work on message stamps only, and
    # a time source would run a Python /clock callback every period on the loop's critical path
    params = {'machine': machine, 'family': family, 'params_file': params_file,
              'mode': args.mode, 'control_rate': args.rate, 'controller_id': controller_id,
              'activate_at': activate_at, 'warmup_periods': warmup,
              'min_command_subscribers': 2}
    if channels:
        params['channels'] = list(channels)
    return params


def start_loop(nodes: NodeSet, args, mi, controllers: list[dict], *, summary_path: Path,
               seed: int, n_ctrl: int, n_rec: int, recorder_clock_subs: int, remote: Host,
               prefix: dict[str, tuple[str, ...]], tag: str = '',
               remaps: dict[str, str] | None = None, ack_timeout: float = 5.0,
               start_gate: str = '', start_timeout: float = 60.0,
               lockstep_timeout: float = 0.5) -> None:
    """Start the plant, the reference and ``controllers`` of one machine (interface ``mi``:
    its nodes run in ``mi.namespace``). ``n_ctrl`` controllers and ``n_rec`` recorders are
    waited for before time starts (``recorder_clock_subs``: the /clock subscriptions of a
    recorder); ``tag`` suffixes the children's names (``plant_crane2``), ``remaps`` go to
    every node (a machine's own clock); ``ack_timeout``: how long the plant waits at the end
    for the recorder to acknowledge its last messages; ``start_gate``: the topic whose message
    starts the plant's time once its graph is connected (several machines started together;
    ``start_timeout`` for both); ``lockstep_timeout``: the plant's longest wait for the
    command of a period."""
    lockstep = args.mode == 'lockstep'
    machine, namespace = mi.machine, mi.namespace
    sfx = f'_{tag}' if tag else ''
    nodes.start(f'plant{sfx}', 'hydro_plants.plant_node', {
        'machine': machine, 'mode': args.mode, 'control_rate': args.rate,
        'duration': args.duration, 'seed': seed, 'params_file': args.plant_params,
        'preset': args.preset, 'load': args.load, 'watchdog_periods': args.watchdog_periods,
        'summary_path': str(summary_path),
        'min_state_subscribers': n_ctrl + n_rec + (0 if lockstep else 1),
        # the reference's tick subscription (made once its output is matched) and the
        # recorder's
        'min_clock_subscribers': (1 + recorder_clock_subs * n_rec) if lockstep else 0,
        'min_topic_subscribers': n_rec,
        'required_subscriber': 'hydro_recorder' if n_rec else '',
        'ack_timeout': ack_timeout, 'start_gate': start_gate, 'start_timeout': start_timeout,
        'lockstep_timeout': lockstep_timeout,
    }, namespace=namespace, ends_run=True, prefix=prefix.get('plant', ()), remaps=remaps)
    nodes.start(f'reference{sfx}', 'hydro_controllers.reference_node', {
        'machine': machine, 'mode': args.mode, 'control_rate': args.rate,
        'trajectory': args.trajectory, 'min_subscribers': n_ctrl + n_rec},
        namespace=namespace, host=remote, prefix=prefix.get('reference', ()), remaps=remaps)
    for c in controllers:
        start_controller(nodes, args, mi, c, c.get('warmup', 0), remote, prefix, sfx, remaps)


def start_controller(nodes: NodeSet, args, mi, c: dict, warmup: int, remote: Host,
                     prefix: dict[str, tuple[str, ...]], sfx: str = '',
                     remaps: dict[str, str] | None = None) -> None:
    """Start one controller node (``c``: family, id, params_file, activate_at, channels)."""
    nodes.start(f"controller_{c['id']}{sfx}", 'hydro_controllers.controller_node',
                controller_params(args, c['family'], c['id'], c.get('params_file', ''),
                                  c.get('activate_at', -1.0), warmup, machine=mi.machine,
                                  channels=c.get('channels')),
                namespace=mi.namespace, node_name=f"controller_{c['id']}", host=remote,
                prefix=prefix.get('controller', ()), remaps=remaps)


# the topic whose message starts the time of every machine of a run_fleet
FLEET_GATE = '/hydro/start'


def fleet_folder(namespace: str) -> str:
    """The run-folder subfolder (and node-name suffix) of the machine in ``namespace`` of a
    :func:`run_fleet`: ``/crane2`` -> ``crane2``."""
    return namespace.strip('/').replace('/', '_')


def fleet_namespaces(machine: str, count: int) -> list[str]:
    """The namespaces of ``count`` machines of one kind in one domain: the machine's own
    namespace numbered, ``/crane1``, ``/crane2``, ..."""
    from hydro_msgs_py.interfaces import machine_interface
    base = machine_interface(machine).namespace
    return [f'{base}{i + 1}' for i in range(count)]


def run_machine(args, out: Path, controllers: list[dict], machine: str, record: bool = True,
                quiet: bool = False, on_progress=None) -> dict:
    """Run one closed-loop node set of ``machine`` (recorder, plant, reference, controllers)
    in the machine's namespace; returns the plant summary. ``controllers``: list of dicts with
    keys family, id and optionally params_file, activate_at, warmup, start_delay_s (wall
    seconds after the run starts; for swap-in controllers), channels (the command channels it
    commands: one controller per hoist; default every channel). ``on_progress(nodes, t)`` is called
    with the run time of the plant's newest status (its ``plant/status`` topic, on whatever host
    the plant runs; fault injection in tests, custom monitoring). ``args`` needs mode, rate,
    duration, seed, plant_params, preset, load, watchdog_periods, trajectory, domain_id, and
    may have the arguments of :func:`add_host_args` (the reference and controllers on
    another host)."""
    return _run_node_set(args, out, controllers, machine, 0, record, quiet, on_progress)[0]


def run_fleet(args, out: Path, controllers: list[dict], machine: str, count: int,
              record: bool = True, quiet: bool = False, on_progress=None) -> list[dict]:
    """Run ``count`` independent closed loops of ``machine`` in one ROS domain, machine i
    (from 1) in namespace ``<machine namespace>i`` (:func:`fleet_namespaces`) with its own
    plant, reference, ``controllers``, simulation clock (``<ns>/clock``, remapped from
    ``/clock``) and sensor-noise seed (``args.seed + i - 1``), and one recorder for all of
    them (``bag/``; wall-clock log times, as there is no one simulation time; every message
    keeps its machine's stamps). Plant summaries in ``<out>/<machine i's name>/``; returns
    them in machine order. Arguments as :func:`run_machine`."""
    if count < 1:
        raise ScenarioError(f'--count must be at least 1, not {count}')
    return _run_node_set(args, out, controllers, machine, count, record, quiet, on_progress)


def _run_node_set(args, out: Path, controllers: list[dict], machine: str, count: int,
                  record: bool, quiet: bool, on_progress) -> list[dict]:
    """:func:`run_machine` (``count`` 0: the machine in its own namespace, recorded in
    simulation time in lockstep) and :func:`run_fleet` (``count`` machines)."""
    from hydro_msgs_py.interfaces import machine_interface
    from hydro_scenarios.graph_monitor import GraphMonitor, check_domain_free
    base = machine_interface(machine)
    lockstep = args.mode == 'lockstep'
    # per machine: interface, tag, summary path, seed, remappings
    loops: list[tuple[Any, str, Path, int, dict[str, str]]] = []
    if count == 0:     # one machine: its own namespace and /clock
        loops.append((base, '', out / 'plant_summary.json', args.seed, {}))
    else:
        for i, ns in enumerate(fleet_namespaces(machine, count)):
            tag = fleet_folder(ns)
            (out / tag).mkdir(parents=True, exist_ok=True)
            loops.append((base.in_namespace(ns), tag, out / tag / 'plant_summary.json',
                          args.seed + i, {'/clock': f'{ns}/clock'}))
    discovery = discovery_of(args)
    remote = remote_host(args, discovery)
    prefix = node_prefixes(args)
    nodes = NodeSet(out, domain_id=args.domain_id, discovery=discovery,
                    check_domain=check_domain_free() if discovery.beyond_localhost else None)
    install_signal_handlers(nodes)
    say = (lambda *a: None) if quiet else (lambda *a: print(*a, flush=True))
    where = '' if remote.local else f'; reference and controllers via {" ".join(remote.prefix)}'
    many = f'; {count} machines, {loops[0][0].namespace} .. {loops[-1][0].namespace}' \
        if count else ''
    say(f'scenario: run folder {out}  (ROS_DOMAIN_ID={nodes.domain_id}, '
        f'{discovery.describe()}{where}{many})')
    try:
        monitor = GraphMonitor(nodes.env)
        for mi, *_ in loops:
            monitor.watch_status(mi.plant_status)
        if count:
            monitor.start_gate(FLEET_GATE)
    except Exception as exc:   # rclpy could not join the domain: nothing has started yet
        nodes.stop()
        raise ScenarioError(f'the scenario could not join ROS domain {nodes.domain_id}: '
                            f'{exc}') from None
    initial = [c for c in controllers if not c.get('start_delay_s')]
    later = [c for c in controllers if c.get('start_delay_s')]
    # controllers that join within the start-up phase are waited for too: otherwise one of
    # them could be counted in place of an initial controller that is not attached yet
    n_ctrl = len(initial) + len([c for c in later if c['start_delay_s'] < 2.0])
    try:
        if record and count == 0:
            # lockstep: log times in simulation time (as `ros2 bag record --use-sim-time`),
            # /clock expected; realtime: wall-clock log times and no /clock to expect
            nodes.start('recorder', 'hydro_recording.recorder_node',
                        {'output': str(out / 'bag'), 'machine': machine,
                         'use_sim_time': lockstep}, namespace=base.namespace,
                        prefix=prefix.get('recorder', ()))
        elif record:
            # several machines: several time lines, so wall-clock log times; each machine's
            # topics and its own clock (lockstep)
            topics = [t for mi, *_ in loops for t in mi.all_topics() if t != mi.clock]
            topics += [remaps['/clock'] for *_, remaps in loops] if lockstep else []
            nodes.start('recorder', 'hydro_recording.recorder_node',
                        {'output': str(out / 'bag'), 'topics': topics},
                        prefix=prefix.get('recorder', ()))
        for mi, tag, summary_path, seed, remaps in loops:
            start_loop(nodes, args, mi, initial, summary_path=summary_path, seed=seed,
                       n_ctrl=n_ctrl, n_rec=1 if record else 0,
                       # one machine: the recorder's time source's /clock subscription and
                       # the recorded /clock; several: the recorded <ns>/clock only
                       recorder_clock_subs=1 if count else 2, remote=remote, prefix=prefix,
                       tag=tag, remaps=remaps,
                       # one recorder takes every machine's messages on shared cores: it may
                       # be seconds behind when a plant ends (the scenario stops the set at
                       # once should it die)
                       ack_timeout=60.0 if count else 5.0,
                       # several machines start their time together, once every one is
                       # connected (else the first ones run alone while the last start up)
                       start_gate=FLEET_GATE if count else '',
                       start_timeout=60.0 + 15.0 * count,
                       # K loops share the cores: a period's answer may wait for K - 1 others
                       lockstep_timeout=0.5 + 0.25 * count)
        t_start = time.monotonic()
        pending = list(later)
        state = {'last': -1.0, 'gate': bool(count)}

        def progress():
            if state['gate'] and monitor.gate_waiters() >= count:
                state['gate'] = False
                monitor.open_gate()
                say(f'scenario: all {count} machines connected: time starts')
            for c in list(pending):
                if time.monotonic() - t_start >= c['start_delay_s']:
                    pending.remove(c)
                    say(f"scenario: starting controller {c['id']} ({c['family']})")
                    for mi, tag, _, _, remaps in loops:
                        start_controller(nodes, args, mi, c, c.get('warmup', 50), remote,
                                         prefix, f'_{tag}' if tag else '', remaps)
            t = monitor.progress()
            if on_progress is not None and t is not None:
                on_progress(nodes, t)
            tty = sys.stderr.isatty()
            # a terminal: one line kept up to date; a log: a line per second of run time
            step = 0.1 if tty else 1.0
            if t is not None and t >= state['last'] + step - 1e-9 and not quiet:
                state['last'] = t
                clock = 'simulated' if lockstep else 'realtime'
                print(f'{chr(13) if tty else ""}scenario: {clock} {t:5.1f} / {args.duration:g} s',
                      end='' if tty else '\n', file=sys.stderr, flush=True)

        # start-up (the plant waits up to 60 s for the graph) plus the run: realtime takes
        # `duration` wall seconds, lockstep runs about real time (a loaded machine: slower;
        # several machines share the cores)
        nodes.wait(timeout=120 + 30 * args.duration * max(1, count), progress=progress)
        if not quiet and sys.stderr.isatty():
            print(file=sys.stderr)
        if record:
            # the recorder first, while the controllers and the reference still run: it
            # drains what their (reliable) writers still hold for it, then closes the bag
            stop_first(nodes.child('recorder'))
    finally:
        nodes.stop()
        monitor.close()
    rec = next((c for c in nodes.children if c.name == 'recorder'), None)
    if rec is not None and rec.returncode not in (0, None):
        raise ScenarioError(f'recorder exited with {rec.returncode}; see {rec.log}')
    return [json.loads(summary_path.read_text()) for _, _, summary_path, _, _ in loops]
