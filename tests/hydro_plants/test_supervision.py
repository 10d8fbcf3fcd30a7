"""The plant's pure supervision logic: bounded per-kind event record, stamp admission, warning
rate limit and the realtime tick schedule (no ROS)."""
from __future__ import annotations

import math

import pytest

from hydro_plants.supervision import (CommandSupervisor, EventLog, RealtimeSchedule,
                                      worth_logging)


def supervisor(**kw) -> CommandSupervisor:
    kw.setdefault('watchdog_periods', 3)
    kw.setdefault('period', 1e-3)
    return CommandSupervisor(1, -1.0, 1.0, 0.0, **kw)


def test_rare_events_survive_a_flapping_watchdog():
    sup = supervisor()
    t = 0.0
    sup.command_for_period(t, [math.nan])          # a rare kind, early
    for cycle in range(1000):                      # trip and recover a thousand times
        for _ in range(3):
            t += 1e-3
            sup.command_for_period(t, None)
        t += 1e-3
        sup.command_for_period(t, [0.1])
    t += 1e-3
    sup.command_for_period(t, [7.0])               # a rare kind, late
    s = sup.summary()
    assert s['event_counts'] == {'rejected_nonfinite': 1, 'watchdog_tripped': 1000,
                                 'watchdog_recovered': 1000, 'clamped': 1}
    assert s['watchdog_trips'] == 1000 and s['rejected_nonfinite'] == 1 and s['clamped'] == 1
    kinds = [e['event'] for e in s['events']]
    assert kinds.count('rejected_nonfinite') == 1 and kinds.count('clamped') == 1
    # bounded: the first and the last few of each kind
    keep = s['events_kept_per_kind']
    assert kinds.count('watchdog_tripped') == keep['first'] + keep['last']
    assert len(s['events']) == 2 + 2 * (keep['first'] + keep['last'])
    times = [e['t'] for e in s['events']]
    assert times == sorted(times)
    assert s['events'][0]['event'] == 'rejected_nonfinite' and s['events'][0]['t'] == 0.0
    assert s['events'][-1] == {'t': round(t, 6), 'event': 'clamped', 'values': [7.0]}


def test_event_log_keeps_first_and_last_of_a_kind():
    log = EventLog(first=2, last=3)
    for i in range(10):
        assert log.add({'t': float(i), 'event': 'clamped'}) == i + 1
    assert [e['t'] for e in log.events()] == [0.0, 1.0, 7.0, 8.0, 9.0]
    assert log.summary()['event_counts'] == {'clamped': 10}


def test_stale_zero_and_future_stamps_are_not_admitted():
    seen = []
    sup = supervisor(on_event=lambda e, n: seen.append((e['event'], n)))
    now = 1.7e9
    assert sup.max_command_age == pytest.approx(3e-3)
    assert sup.admit(now, now - 1e-3, now)                  # one period old: fine
    assert not sup.admit(now, 0.0, now)                      # a zero stamp: 57 years old
    assert not sup.admit(now, now - 0.5, now)                # far stale
    assert not sup.admit(now, now + 10.0, now)               # from the future
    assert sup.admit(now, now + 0.5e-3, now)                 # within the tolerance
    assert sup.report.stale == 3
    events = sup.summary()['events']
    assert [e['reason'] for e in events] == ['stale', 'stale', 'future']
    assert all(e['t'] == round(now, 6) and e['event'] == 'stale_command' for e in events)
    assert seen == [('stale_command', 1), ('stale_command', 2), ('stale_command', 3)]


def test_warnings_are_rate_limited():
    logged = [n for n in range(1, 5001) if worth_logging(n, first=5, every=1000)]
    assert logged == [1, 2, 3, 4, 5, 1000, 2000, 3000, 4000, 5000]


def run_schedule(period, duration, tick_cost):
    """Drive a schedule with a fake wall clock: each tick's work takes ``tick_cost(k)`` s."""
    sched = RealtimeSchedule(period, duration, start=100.0)
    now = 100.0
    ticks = []
    while True:
        now = max(now, sched.due)           # the loop waits for the slot
        tick = sched.tick(now)
        ticks.append(tick)
        now += tick_cost(len(ticks))
        if tick.done:
            return sched, ticks, now - 100.0


def test_on_time_ticks_give_duration_times_rate_periods():
    sched, ticks, wall = run_schedule(1e-3, 0.5, lambda k: 1e-4)
    assert len(ticks) == 500 and not any(t.late for t in ticks)
    assert sched.simulated == pytest.approx(0.5)
    assert all(t.elapsed == pytest.approx(1e-3) for t in ticks)


def test_realtime_duration_is_wall_time_when_ticks_are_late():
    # a loop that needs 1.5 periods per tick cannot keep the rate: the run still ends after
    # `duration` of wall time, with fewer ticks, each integrating the time that passed
    sched, ticks, wall = run_schedule(1e-3, 0.5, lambda k: 1.5e-3)
    assert 0.5 <= wall < 0.5 + 2e-3
    assert len(ticks) < 500
    assert sched.simulated == pytest.approx(ticks[-1].elapsed + sum(t.elapsed for t in ticks[:-1]))
    assert sched.simulated == pytest.approx(0.5, abs=2e-3)
    assert sum(t.skipped for t in ticks) > 0          # missed slots skipped, not burst


def test_a_long_stall_is_capped_and_counted_late():
    sched, ticks, wall = run_schedule(1e-3, 0.1, lambda k: 0.05 if k == 10 else 1e-4)
    stalled = ticks[10]
    assert stalled.late and stalled.elapsed == pytest.approx(10e-3)   # capped at 10 periods
    assert stalled.skipped == 49
    assert wall >= 0.1 and sched.simulated < wall


def test_duration_zero_never_ends():
    sched = RealtimeSchedule(1e-3, 0.0, start=0.0)
    assert not any(sched.tick(sched.due).done for _ in range(10000))
