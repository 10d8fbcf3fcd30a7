"""The pressure-coupling drive as a plug-in: its plant adapter, its speed references (trajectory
types of its own, found through their entry points) and the registry's view of it."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydro_msgs_py import plugins
from hydro_controllers.trajectories import (make_trajectory, plugin_trajectory_types,
                                            reference)
from hydro_controllers.pressure_coupling_drive import references as refs
from hydro_plants.machines import make_adapter

RPM = 2 * math.pi / 60


def _samples(traj, dt=1e-3, tail=2.0):
    t = np.arange(0.0, traj.duration + tail, dt)
    return t, np.array([traj.sample(x) for x in t])


# --- references --------------------------------------------------------------------------------

@pytest.mark.parametrize('name', sorted(refs.PAPER_REFERENCES))
def test_each_reference_is_its_own_derivatives(name):
    """position, velocity, acceleration, jerk of every paper reference are each the derivative
    of the one before (central differences at 1 ms, away from the sine's one w'' step)."""
    traj = make_trajectory(refs.PAPER_REFERENCES[name])
    t, s = _samples(traj)
    for k, tol in ((0, 1e-4), (1, 1e-3)):
        d = np.gradient(s[:, k], t)[1:-1]
        assert np.max(np.abs(d - s[1:-1, k + 1])) < tol * max(1.0, np.max(np.abs(s[:, k + 1])))
    jerk_fd = np.gradient(s[:, 2], t)[1:-1]
    bad = np.abs(jerk_fd - s[1:-1, 3]) > 1e-2 * max(1.0, np.max(np.abs(s[:, 3])))
    assert bad.sum() <= 4        # the sine's w'' steps once, at the lead-in's end
    assert np.all(np.isfinite(s))
    assert abs(s[0, 1]) < 1e-12 and abs(s[0, 2]) < 1e-12     # from rest


def test_multiple_step_holds_the_papers_levels():
    traj = make_trajectory(refs.PAPER_REFERENCES['multiple_step'])
    for k, level in enumerate([0, 300, 600, 900, 600, 300]):
        _, w, a, _ = traj.sample(k * 10.0 + 5.0)
        assert w == pytest.approx(level * RPM, abs=1e-9) and a == pytest.approx(0.0, abs=1e-12)
    assert traj.duration == pytest.approx(60.25)


def test_ten_mode_matches_the_published_summary():
    s = refs.ten_mode_summary()
    assert s['duration_s'] == 135.0 and s['peak_kmh'] == 40.0
    assert s['distance_km'] == pytest.approx(0.664, rel=0.005)
    assert s['mean_kmh'] == pytest.approx(17.7, rel=0.005)
    traj = make_trajectory({'type': 'ten_mode', 'peak': 1000, 'repeats': 2})
    _, st = _samples(traj, dt=0.01)
    assert np.max(st[:, 1]) == pytest.approx(1000 * RPM, rel=1e-9)
    assert traj.duration == pytest.approx(270.5)


def test_sine_and_triangle_shapes():
    sine = make_trajectory(refs.PAPER_REFERENCES['sine'])
    # after the lead-in: 500 - 300 cos(2 pi 0.05 (t - 5)) rpm
    for t in (5.0, 10.0, 15.0, 25.0):
        assert sine.sample(t)[1] == pytest.approx(
            (500 - 300 * math.cos(2 * math.pi * 0.05 * (t - 5.0))) * RPM, rel=1e-12)
    tri = make_trajectory(refs.PAPER_REFERENCES['triangle'])
    # held for one blend (2 s), then linear at 800 rpm per 20 s, up and down
    assert tri.sample(1.0)[1] == 0.0
    assert tri.sample(12.0)[1] == pytest.approx(400 * RPM, rel=1e-12)
    assert tri.sample(12.0)[2] == pytest.approx(40 * RPM, rel=1e-12)
    assert tri.sample(32.0)[1] == pytest.approx(400 * RPM, rel=1e-12)
    assert tri.sample(32.0)[2] == pytest.approx(-40 * RPM, rel=1e-12)


def test_rad_s_unit_and_the_reference_message():
    a = make_trajectory({'type': 'speed_profile', 'points': [[0, 0], [2, 10], [4, 10]],
                         'blend': 0.5, 'unit': 'rad/s'})
    assert a.sample(3.0)[1] == pytest.approx(10.0)
    r = reference(a, 3.0)
    assert r.velocity == [pytest.approx(10.0)] and len(r.position) == 1


@pytest.mark.parametrize('spec, words', [
    ({'type': 'speed_steps', 'levels': [0, 100], 'hold': 1.0, 'rise': 2.0}, ['rise']),
    ({'type': 'speed_steps', 'levels': 'fast'}, ['levels']),
    ({'type': 'speed_profile', 'points': [[0, 0], [0, 1]]}, ['increase']),
    ({'type': 'speed_profile', 'points': [[0, 0], [1, 1]], 'blend': 5.0}, ['blend']),
    ({'type': 'speed_sine', 'offset': 1, 'amplitude': 1, 'frequency': 0}, ['frequency']),
    ({'type': 'ten_mode', 'unit': 'mph'}, ['unit']),
    ({'type': 'speed_triangle', 'high': 800, 'colour': 1}, ['unknown colour']),
])
def test_bad_reference_specs_are_named(spec, words):
    with pytest.raises(ValueError) as exc:
        make_trajectory(spec)
    for w in words:
        assert w in str(exc.value)


def test_the_reference_types_come_from_entry_points():
    types = plugin_trajectory_types()
    assert {'speed_profile', 'speed_steps', 'speed_sine', 'speed_triangle',
            'ten_mode'} <= set(types)
    with pytest.raises(ValueError) as exc:
        make_trajectory({'type': 'speed_stepz'})
    assert 'speed_steps' in str(exc.value) and 'cycloidal' in str(exc.value)


# --- the plant adapter ---------------------------------------------------------------------------

def _adapter(**kw):
    kw.setdefault('seed', 1)
    kw.setdefault('preset', '')
    return make_adapter('pressure_coupling_drive', params_file='', control_period=0.002, **kw)


def test_adapter_measures_what_the_interface_names():
    a = _adapter()
    mi = plugins.interface('pressure_coupling_drive')
    m = a.measure(0)
    assert len(m.position) == len(m.velocity) == len(m.effort) == len(mi.joints) == 1
    assert set(m.pressures) == set(mi.pressures) == {'hp', 'lp'}
    assert len(m.torque) == len(mi.torque_frames) == 1
    assert m.pressures['hp'] == pytest.approx(140e5, abs=1e5)     # the file's initial 140 bar
    assert len(mi.commands) == 3 and a.neutral == 0.0


def test_adapter_channels_drive_the_model():
    a = _adapter(sensor_noise=False)
    for k in range(2500):                                  # 5 s at 3 V, pump on, no brake
        a.step(k * 0.002, [3.0, 1.0, 0.0])
    w_free = a.true_state()['speed']
    assert w_free > 50.0
    b = _adapter(sensor_noise=False)
    for k in range(2500):                                  # the same with a 50 N m brake
        b.step(k * 0.002, [3.0, 1.0, 50.0])
    # the brake's impulse 50 N m x ~5 s against J = 2.5 kg m^2: ~100 rad/s slower
    assert w_free - b.true_state()['speed'] > 50.0
    # channel values beyond their ranges are limited per channel
    assert a.channels([50.0, 0.7, 500.0]) == (10.0, 1.0, 200.0)
    assert a.channels([-50.0, -0.9, -3.0]) == (-10.0, -1.0, 0.0)
    assert a.channels([1.0, 0.2, 1.0])[1] == 0.0


def test_neutral_coasts_the_flywheel_down():
    a = _adapter(sensor_noise=False)
    for k in range(2500):
        a.step(k * 0.002, [3.0, 1.0, 0.0])
    w0 = a.true_state()['speed']
    for k in range(2500):
        a.step(5.0 + k * 0.002, [0.0, 0.0, 0.0])
    s = a.true_state()
    assert abs(s['displacement_ratio']) < 0.02 and s['pump_on'] == 0.0
    assert 0.0 <= s['speed'] < w0


def test_the_plant_loads_external_torque_adds_to_the_shaft():
    """The plant node's load (a signed torque along +w) reaches the model as its external
    torque, bit for bit; and it slows the shaft."""
    from hydro_plants.pressure_coupling_drive import PressureCouplingDrive, load_drive_params
    a = _adapter(sensor_noise=False, load='step:torque=-30,start=1')
    b = _adapter(sensor_noise=False)
    m = PressureCouplingDrive(load_drive_params(), control_period=0.002)
    m.reset()
    for k in range(1000):
        a.step(k * 0.002, [3.0, 1.0, 0.0])
        b.step(k * 0.002, [3.0, 1.0, 0.0])
        m.step_one(3.0, 1.0, 0.0, -30.0 if k * 0.002 >= 1.0 else 0.0)
    assert np.array_equal(a.model.states, m.states)
    # -30 N m for 1 s on 2.5 kg m^2: 12 rad/s less, a little less through the speed-dependent
    # losses and the accumulator's pressure
    assert 10.0 < b.true_state()['speed'] - a.true_state()['speed'] < 12.0


def test_presets_are_refused_and_files_checked(tmp_path):
    with pytest.raises(ValueError, match='no presets'):
        _adapter(preset='heavy')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('model: pressure_coupling_drive\nflywheel: {inertia: -1}\n')
    with pytest.raises(ValueError, match='inertia'):
        make_adapter('pressure_coupling_drive', params_file=str(bad), preset='',
                     control_period=0.002, seed=0)


def test_twenty_seconds_with_the_pressure_switch_stay_finite_and_in_band():
    """20 s drawing from the accumulator with the pump on its own pressure switch: finite,
    the HP pressure within the switch's band (a little over 150 bar at the switch-off)."""
    a = _adapter()
    ps = []
    for k in range(10000):
        a.step(k * 0.002, [2.0, -1.0, 0.0])
        ps.append(a.true_state()['hp_pressure'])
    assert a.finite()
    assert a.model.time == pytest.approx(20.0)
    assert 124e5 < min(ps[500:]) and max(ps) < 152e5
