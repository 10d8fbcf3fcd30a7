"""Shared pytest fixtures: DDS isolation for tests that start real node processes.

``ros_env`` reserves a ROS domain id for one test (1..100, never 0) with the same lock files
as ``hydro_scenarios.orchestration.reserve_domain`` (``<tmp>/hydro-domains/<id>.lock``), so
tests and scenario runs on one machine never share a domain, and limits discovery to this host
(``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``). ``children`` collects child processes and kills
whatever is still running when the test ends. ``realtime_envelope`` judges a realtime run by
its own deadline figures (a test of realtime data asserts what the run's timing allows).
"""
from __future__ import annotations

import fcntl
import json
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


#: a realtime run with more of its periods off their command than this is not judged: its
#: recording no longer shows what the plant was given (the test says so and skips)
REALTIME_MAX_OFF = 0.25


class RealtimeEnvelope:
    """A realtime run's own timing figures (``plant_summary.json``): ``off``, the share of
    the period slots the plant integrated without that period's command (periods without a
    valid command, the watchdog's count, plus slots skipped by late ticks), the watchdog's
    trips, the command age's p99; ``tolerance(base, per_off)`` widens a quiet machine's
    tolerance by ``per_off`` per unit of ``off`` (a command applied a period late or held
    acts as timing noise on the input, growing with how often it happens)."""

    def __init__(self, run_dir: Path) -> None:
        ps = json.loads((Path(run_dir) / 'plant_summary.json').read_text())
        rt, sup = ps.get('realtime') or {}, ps['supervisor']
        skipped = int(rt.get('skipped_slots', 0))
        slots = max(int(ps['periods']) + skipped, 1)
        self.off = (int(sup['missed_periods']) + skipped) / slots
        self.trips = int(sup['watchdog_trips'])
        self.p99_age = rt.get('command_age_p99_s')
        self.text = (f"{sup['missed_periods']} of {ps['periods']} periods without a valid "
                     f"command, {skipped} skipped, {rt.get('deadline_misses', 0)} deadline "
                     f"misses, {self.trips} watchdog trips, command age p99 "
                     f"{1e3 * (self.p99_age or 0.0):.2f} ms")

    def tolerance(self, base: float, per_off: float) -> float:
        return base + per_off * self.off

    def require_judgeable(self) -> None:
        if self.off > REALTIME_MAX_OFF:
            pytest.skip(f'the machine was too loaded for this realtime run to be judged '
                        f'({self.text}: {100 * self.off:.0f} % of the periods off their '
                        f'command, more than {100 * REALTIME_MAX_OFF:.0f} %)')


@pytest.fixture
def realtime_envelope():
    """``realtime_envelope(run_dir)``: the run's :class:`RealtimeEnvelope`, printed (pytest -s
    or the failure report shows it) and checked judgeable (else the test skips, saying why)."""
    def judge(run_dir: Path) -> RealtimeEnvelope:
        env = RealtimeEnvelope(run_dir)
        print(f'realtime run: {env.text}')
        env.require_judgeable()
        return env
    return judge
