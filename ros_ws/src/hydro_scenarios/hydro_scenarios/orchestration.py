"""Starting and supervising a set of hydro nodes as separate OS processes.

Used by every scenario script (no launch files): each node is its own process in its own
process group, on a ROS domain id reserved for this run (a lock file per domain id, so runs on
one machine never share a domain; with discovery beyond this host, also checked free on the
network, see :class:`hydro_scenarios.graph_monitor.GraphMonitor`), with DDS discovery limited
to this host unless the user asks for more (:class:`Discovery`). A node runs on this computer
or, through a command prefix, in another network namespace or on another computer
(:class:`Host`). The set is stopped on completion, Ctrl-C, SIGTERM or any child's failure; no
child outlives the scenario.
"""
from __future__ import annotations

import atexit
import fcntl
import os
import random
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

LOCK_DIR = Path(tempfile.gettempdir()) / 'hydro-domains'


class ScenarioError(RuntimeError):
    """A node failed, the graph did not connect, or the run was interrupted."""


def reserve_domain(preferred: int | None = None,
                   exclude: frozenset[int] = frozenset()) -> tuple[int, Any]:
    """Reserve a ROS domain id (1..100) for this run; returns (id, lock handle to keep).
    ``exclude``: ids found in use elsewhere (another host) in this reservation."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    candidates = [d for d in range(1, 101) if d not in exclude]
    random.Random(os.getpid() ^ time.time_ns()).shuffle(candidates)
    if preferred is not None:
        candidates = [preferred]
    for dom in candidates:
        fh = open(LOCK_DIR / f'{dom}.lock', 'w')
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            continue
        return dom, fh
    raise ScenarioError('no free ROS domain id (all of 1..100 are in use by other runs)'
                        if preferred is None else f'ROS domain id {preferred} is in use')


DISCOVERY_RANGES = ('localhost', 'subnet')
TRANSPORTS = ('default', 'udp')


@dataclass(frozen=True)
class Discovery:
    """How the run's DDS participants find each other (ROS 2 Jazzy's discovery settings).

    ``range``: ``localhost`` (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: this host only, the
    default) or ``subnet`` (multicast discovery on the attached subnets). ``peers``: addresses
    (or host names) asked directly by unicast (``ROS_STATIC_PEERS``), for networks without
    multicast or to reach exactly the hosts of the run. ``transport``: ``default`` (the RMW's:
    shared memory between processes of one host, UDP between hosts) or ``udp`` (UDPv4 only,
    ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``): needed where two "hosts" share one kernel, as
    network namespaces do, so that their traffic really crosses the link between them.
    """

    range: str = 'localhost'
    peers: tuple[str, ...] = ()
    transport: str = 'default'

    def __post_init__(self) -> None:
        if self.range not in DISCOVERY_RANGES:
            raise ValueError(f'discovery range {self.range!r}: expected one of '
                             f'{", ".join(DISCOVERY_RANGES)}')
        if self.transport not in TRANSPORTS:
            raise ValueError(f'transport {self.transport!r}: expected one of '
                             f'{", ".join(TRANSPORTS)}')
        for peer in self.peers:
            if not peer or any(c in peer for c in ' ;,'):
                raise ValueError(f'bad static peer {peer!r}: one address or host name each')

    @property
    def beyond_localhost(self) -> bool:
        return self.range != 'localhost' or bool(self.peers)

    def env(self) -> dict[str, str]:
        """The environment variables of these settings (every one set, so that a child on
        another host does not inherit a different value there)."""
        env = {'ROS_AUTOMATIC_DISCOVERY_RANGE': self.range.upper(),
               'ROS_STATIC_PEERS': ';'.join(self.peers)}
        if self.transport == 'udp':
            env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
        return env

    def describe(self) -> str:
        text = 'localhost only' if self.range == 'localhost' else 'subnet discovery'
        if self.peers:
            text += ', static peers ' + ', '.join(self.peers)
        if self.transport == 'udp':
            text += ', UDP only'
        return text


# the variables a node on another host must get from the scenario (see Host)
ROS_VARS = ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_STATIC_PEERS',
            'FASTDDS_BUILTIN_TRANSPORTS', 'FASTRTPS_DEFAULT_PROFILES_FILE', 'RMW_IMPLEMENTATION',
            'PYTHONUNBUFFERED', 'RCUTILS_COLORIZED_OUTPUT')

# Fast DDS defaults of every node of a run. A reliable writer repairs a lost sample when a
# reader answers its heartbeat, and the reader delivers nothing of that topic after the gap
# until then; Fast DDS's default heartbeat period is 3 s. Samples are lost on a link that
# loses packets, and on one busy host too, when a slow reader's shared-memory port is full
# (several machines on two cores: one plant's joint_torque stuck for seconds behind such a
# gap, lost when the plant exited; lockstep periods stalled past the plant's lockstep
# timeout: a missed period, a different recording). 50 ms repairs a loss within a few
# periods' time at the cost of one small heartbeat message per writer with unacknowledged
# samples every 50 ms.
DDS_PROFILE = '''<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <publisher profile_name="hydro_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </publisher>
</profiles>
'''


def ros_env(domain_id: int, localhost: bool = True,
            discovery: Discovery | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    if discovery is not None:
        env.pop('FASTDDS_BUILTIN_TRANSPORTS', None)
        env.update(discovery.env())
    elif localhost:
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    return env


@dataclass(frozen=True)
class Host:
    """Where a node process runs: this computer (no ``prefix``), or wherever a command prefix
    takes it.

    * ``ip netns exec B``: another network namespace of this computer; the command and the
      environment pass through as they are (``shell=False``).
    * ``ssh -tt user@hostB``: another computer. ssh takes one command line (``shell=True``,
      the default when the prefix starts with ``ssh``): the node's command, the ROS
      environment variables of the run (:data:`ROS_VARS`) and its parameter file travel quoted
      inside it; the parameter file is written to ``workdir`` there. ``-tt`` gives the remote
      command a terminal, so it ends when the connection does (a stopped scenario leaves
      nothing running there). The other computer needs hydro installed; ``python`` is its
      interpreter (default: the path of this one, i.e. the same checkout path on both).

    The node's output comes back through the prefix into the local ``logs/<name>.log``.
    """

    name: str = 'local'
    prefix: tuple[str, ...] = ()
    shell: bool = False
    python: str = ''
    workdir: str = ''

    @classmethod
    def from_prefix(cls, text: str, name: str = 'remote', python: str = '',
                    shell: bool | None = None) -> Host:
        """A host from a command prefix as a user types it (``"ssh -tt robot@10.0.0.2"``)."""
        prefix = tuple(shlex.split(text))
        if not prefix:
            raise ValueError('empty command prefix')
        if shell is None:
            shell = os.path.basename(prefix[0]) == 'ssh'
        return cls(name, prefix, shell, python)

    @property
    def local(self) -> bool:
        return not self.prefix

    def command(self, argv: list[str], env: dict[str, str],
                files: dict[str, str] | None = None) -> list[str]:
        """The command line that runs ``argv`` (a node's: its interpreter first) with the
        run's environment ``env`` on this host. ``files``: local files (path: text) that
        ``argv`` or ``env`` refer to by path; re-created in ``workdir`` on a ``shell`` host."""
        if self.python:
            argv = [self.python if a == sys.executable else a for a in argv]
        else:
            argv = list(argv)
        if not self.shell:
            return [*self.prefix, *argv]
        workdir = self.workdir or f'/tmp/hydro-{env.get("ROS_DOMAIN_ID", "0")}-{os.getpid()}'
        steps = [f'mkdir -p {shlex.quote(workdir)}']
        moved = {}
        for local, text in (files or {}).items():
            moved[local] = remote = f'{workdir}/{Path(local).name}'
            steps.append(f'printf %s {shlex.quote(text)} > {shlex.quote(remote)}')
        argv = [moved.get(a, a) for a in argv]
        assign = [f'{k}={moved.get(env[k], env[k])}' for k in ROS_VARS if k in env]
        steps.append('exec env ' + ' '.join(shlex.quote(a) for a in [*assign, *argv]))
        return [*self.prefix, ' && '.join(steps)]


LOCAL = Host()


@dataclass
class Child:
    name: str
    proc: subprocess.Popen
    log: Path
    expected_exit: bool = False   # True for the node whose exit ends the run (the plant)
    returncode: int | None = None
    may_exit: bool = False        # its exit does not fail the run (e.g. killed on purpose)


@dataclass
class NodeSet:
    """A set of node processes of one run.

    ``run_dir``: where ``logs/<name>.log`` and ``params/<name>.yaml`` go.
    """

    run_dir: Path
    domain_id: int | None = None
    localhost: bool = True
    children: list[Child] = field(default_factory=list)
    discovery: Discovery | None = None
    # called with the reserved domain id and the run's environment: a reason the domain is in
    # use elsewhere (another host), or None; a busy domain is given up and another reserved
    check_domain: Any = None
    cleaned_segments: int = 0   # DDS shared-memory segments of killed nodes removed by stop()

    def __post_init__(self) -> None:
        self.run_dir = Path(self.run_dir)
        (self.run_dir / 'logs').mkdir(parents=True, exist_ok=True)
        (self.run_dir / 'params').mkdir(parents=True, exist_ok=True)
        preferred, busy = self.domain_id, set[int]()
        while True:
            self.domain_id, self._lock = reserve_domain(preferred, frozenset(busy))
            self.env = ros_env(self.domain_id, self.localhost, self.discovery)
            self.profile_file = self.run_dir / 'params' / 'fastdds.xml'
            if not os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE'):
                # a user's own profile file wins
                self.profile_file.write_text(DDS_PROFILE)
                self.env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(self.profile_file)
            why = self.check_domain(self.domain_id, self.env) if self.check_domain else None
            if why is None:
                break
            self._lock.close()
            if preferred is not None or len(busy) >= 20:
                raise ScenarioError(f'ROS domain id {self.domain_id} is in use on the network: '
                                    f'{why}' + ('' if preferred is not None else
                                                f' (and {len(busy)} others tried)'))
            busy.add(self.domain_id)
        atexit.register(self.stop)

    def start(self, name: str, module: str, params: dict[str, Any], namespace: str = '',
              node_name: str | None = None, ends_run: bool = False,
              host: Host = LOCAL, prefix: tuple[str, ...] = (),
              remaps: dict[str, str] | None = None) -> Child:
        """Start ``python -m module`` with its ROS parameters in ``params/<name>.yaml``, on
        ``host`` (default this computer), run by ``prefix`` there (e.g. ``chrt -f 50``,
        ``taskset -c 1``: scheduling priority, CPU affinity), with the topic remappings
        ``remaps`` (``{'/clock': '/crane2/clock'}``: a machine's own clock)."""
        pfile = self.run_dir / 'params' / f'{name}.yaml'
        text = yaml.safe_dump({'/**': {'ros__parameters': params}}, sort_keys=False)
        pfile.write_text(text)
        cmd = [sys.executable, '-m', module, '--ros-args', '--params-file', str(pfile)]
        if namespace:
            cmd += ['-r', f'__ns:={namespace}']
        if node_name:
            cmd += ['-r', f'__node:={node_name}']
        for src, dst in (remaps or {}).items():
            cmd += ['-r', f'{src}:={dst}']
        cmd = [*prefix, *cmd]
        if not host.local:
            files = {str(pfile): text}
            if self.env.get('FASTRTPS_DEFAULT_PROFILES_FILE') == str(self.profile_file):
                files[str(self.profile_file)] = DDS_PROFILE
            cmd = host.command(cmd, self.env, files)
        return self.start_cmd(name, cmd, ends_run=ends_run)

    def start_cmd(self, name: str, cmd: list[str], ends_run: bool = False) -> Child:
        """Start any command as a child of this set (its output in ``logs/<name>.log``)."""
        log = self.run_dir / 'logs' / f'{name}.log'
        fh = open(log, 'w')
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=self.env,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        fh.close()
        child = Child(name, proc, log, expected_exit=ends_run)
        self.children.append(child)
        return child

    def child(self, name: str) -> Child:
        return next(c for c in self.children if c.name == name)

    def poll(self) -> list[Child]:
        """Children that have exited since the last poll."""
        done = []
        for c in self.children:
            if c.returncode is None and c.proc.poll() is not None:
                c.returncode = c.proc.returncode
                done.append(c)
        return done

    def wait(self, timeout: float, progress=None) -> None:
        """Wait until every child marked ``ends_run`` (the plant; each plant of a run with
        several machines) has exited. Raises :class:`ScenarioError` if any child fails or
        exits early, or on timeout."""
        deadline = time.monotonic() + timeout
        while True:
            for c in self.poll():
                if c.expected_exit:
                    if c.returncode != 0:
                        raise ScenarioError(f'{c.name} failed (exit {c.returncode}); '
                                            f'see {c.log}:\n{tail(c.log)}')
                    if all(x.returncode is not None for x in self.children
                           if x.expected_exit):
                        return
                    continue
                if c.may_exit:
                    continue
                raise ScenarioError(f'{c.name} exited unexpectedly (exit {c.returncode}); '
                                    f'see {c.log}:\n{tail(c.log)}')
            if time.monotonic() > deadline:
                raise ScenarioError(f'run did not finish within {timeout:.0f} s')
            if progress is not None:
                progress()
            time.sleep(0.1)

    def stop(self, grace: float = 10.0) -> None:
        """SIGINT every running child, then SIGKILL what is left after ``grace`` seconds."""
        running = [c for c in self.children if c.proc.poll() is None]
        for c in running:
            _signal_group(c.proc, signal.SIGINT)
        deadline = time.monotonic() + grace
        for c in running:
            try:
                c.proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                _signal_group(c.proc, signal.SIGKILL)
                c.proc.wait(timeout=5)
        for c in self.children:
            # a node's own children (none today) go with its process group
            _signal_group(c.proc, signal.SIGKILL)
            if c.returncode is None:
                c.returncode = c.proc.returncode
        # the domain id is free again for other runs (an in-process caller, such as a test
        # session, would otherwise hold the lock of every run it made until it exits)
        self._lock.close()
        if any(c.returncode is not None and c.returncode < 0 for c in self.children):
            # a node killed by a signal could not remove its DDS shared-memory segments
            from hydro_scenarios.shm import clean_zombie_segments
            self.cleaned_segments += clean_zombie_segments()


def _signal_group(proc: subprocess.Popen, sig: int) -> None:
    try:
        os.killpg(proc.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def tail(path: Path, lines: int = 15) -> str:
    try:
        return '\n'.join(Path(path).read_text(errors='replace').splitlines()[-lines:])
    except OSError:
        return ''


def install_signal_handlers(nodes: NodeSet) -> None:
    """Ctrl-C / SIGTERM stop the whole node set and exit 130 / 143."""
    def handler(signum, _frame):
        print(f'\nscenario: signal {signum}: stopping all nodes', file=sys.stderr)
        nodes.stop(grace=5.0)
        sys.exit(128 + signum)
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
