"""Shared pytest fixtures: DDS isolation for tests that start real node processes.

``ros_env`` reserves a ROS domain id for one test (1..100, never 0) with the same lock files
as ``hydro_scenarios.orchestration.reserve_domain`` (``<tmp>/hydro-domains/<id>.lock``), so
tests and scenario runs on one machine never share a domain, and limits discovery to this host
(``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``). ``children`` collects child processes and kills
whatever is still running when the test ends.
"""
from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import tempfile
from pathlib import Path

import pytest

LOCK_DIR = Path(tempfile.gettempdir()) / 'hydro-domains'


def _reserve_domain() -> tuple[int, object]:
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    first = os.getpid() % 100
    for i in range(100):
        dom = 1 + (first + 7 * i) % 100   # 7 and 100 are coprime: every id is tried once
        fh = open(LOCK_DIR / f'{dom}.lock', 'w')
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            continue
        return dom, fh
    raise RuntimeError('no free ROS domain id in 1..100')


@pytest.fixture
def ros_env(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """Environment for child processes: a reserved ROS_DOMAIN_ID, localhost-only discovery.

    The test process itself gets the same settings (for in-process rclpy).
    """
    dom, lock = _reserve_domain()
    settings = {'ROS_DOMAIN_ID': str(dom), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                'PYTHONUNBUFFERED': '1', 'RCUTILS_COLORIZED_OUTPUT': '0'}
    for key, value in settings.items():
        monkeypatch.setenv(key, value)
    monkeypatch.delenv('ROS_STATIC_PEERS', raising=False)
    monkeypatch.delenv('ROS_LOCALHOST_ONLY', raising=False)
    env = dict(os.environ)
    try:
        yield env
    finally:
        lock.close()  # type: ignore[attr-defined]


@pytest.fixture
def children() -> list[subprocess.Popen]:
    """Append every ``Popen`` (started with ``start_new_session=True``) here; all are killed
    (their process groups) when the test ends, whatever happened."""
    procs: list[subprocess.Popen] = []
    try:
        yield procs
    finally:
        for p in procs:
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    p.kill()
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass
