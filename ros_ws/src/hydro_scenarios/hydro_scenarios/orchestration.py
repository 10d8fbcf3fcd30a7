"""Starting and supervising a set of hydro nodes as separate OS processes.

Used by every scenario script (no launch files): each node is its own process in its own
process group, on a ROS domain id reserved for this run (a lock file per domain id, so runs on
one machine never share a domain), with DDS discovery limited to this host unless the user
asks for more. The set is stopped on completion, Ctrl-C, SIGTERM or any child's failure; no
child outlives the scenario.
"""
from __future__ import annotations

import atexit
import fcntl
import os
import random
import re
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


def reserve_domain(preferred: int | None = None) -> tuple[int, Any]:
    """Reserve a ROS domain id (1..100) for this run; returns (id, lock handle to keep)."""
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    candidates = list(range(1, 101))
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


def ros_env(domain_id: int, localhost: bool = True) -> dict[str, str]:
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    if localhost:
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    return env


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

    def __post_init__(self) -> None:
        self.run_dir = Path(self.run_dir)
        (self.run_dir / 'logs').mkdir(parents=True, exist_ok=True)
        (self.run_dir / 'params').mkdir(parents=True, exist_ok=True)
        self.domain_id, self._lock = reserve_domain(self.domain_id)
        self.env = ros_env(self.domain_id, self.localhost)
        atexit.register(self.stop)

    def start(self, name: str, module: str, params: dict[str, Any], namespace: str = '',
              node_name: str | None = None, ends_run: bool = False) -> Child:
        """Start ``python -m module`` with its ROS parameters in ``params/<name>.yaml``."""
        pfile = self.run_dir / 'params' / f'{name}.yaml'
        pfile.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}, sort_keys=False))
        cmd = [sys.executable, '-m', module, '--ros-args', '--params-file', str(pfile)]
        if namespace:
            cmd += ['-r', f'__ns:={namespace}']
        if node_name:
            cmd += ['-r', f'__node:={node_name}']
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
        """Wait until the child marked ``ends_run`` exits. Raises :class:`ScenarioError` if
        any child fails or exits early, or on timeout."""
        deadline = time.monotonic() + timeout
        while True:
            for c in self.poll():
                if c.expected_exit:
                    if c.returncode != 0:
                        raise ScenarioError(f'{c.name} failed (exit {c.returncode}); '
                                            f'see {c.log}:\n{tail(c.log)}')
                    return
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


_T_RE = re.compile(rb'progress t=([0-9.]+)')


def last_progress(log: Path) -> float | None:
    """The last simulated time a plant log reported (``progress t=...``)."""
    try:
        with open(log, 'rb') as f:
            f.seek(0, 2)
            size = f.tell()
            f.seek(max(0, size - 4096))
            hits = _T_RE.findall(f.read())
        return float(hits[-1]) if hits else None
    except OSError:
        return None


def install_signal_handlers(nodes: NodeSet) -> None:
    """Ctrl-C / SIGTERM stop the whole node set and exit 130 / 143."""
    def handler(signum, _frame):
        print(f'\nscenario: signal {signum}: stopping all nodes', file=sys.stderr)
        nodes.stop(grace=5.0)
        sys.exit(128 + signum)
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
