"""Physics sanity of the pneumatic rodless cylinder (Ning & Bone;
docs/models/pneumatic_cylinder.md)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydro_plants.machines import make_adapter
from hydro_plants.pneumatic_cylinder.adapter import PneumaticAdapter
from hydro_plants.paramfile import ParameterError
from hydro_plants.pneumatic_cylinder import (PneumaticCylinder, PneumaticParams,
                                             linearised_coefficients, load_pneumatic_params)
from hydro_plants.pneumatic_cylinder import kernels as k
from hydro_plants.pneumatic_cylinder.model import null_pressures
from hydro_plants.pneumatic_cylinder.valve import ValveTable, flow_function
from hydro_plants.pneumatic_cylinder.sensors import PneumaticSensors

PRESETS = ('horizontal_5.8kg', 'horizontal_10.8kg', 'horizontal_1.9kg', 'vertical_5.8kg',
           'vertical_10.8kg', 'vertical_1.9kg')


@pytest.fixture(scope='module')
def params() -> PneumaticParams:
    return load_pneumatic_params()


def test_packaged_parameters_are_the_papers(params):
    assert params.area == pytest.approx(4.909e-4, rel=1e-3)          # 25 mm bore
    assert params.stroke == 0.6 and params.half_stroke == 0.3
    assert params.supply_pressure == pytest.approx(0.65e6 + 101325)   # 0.65 MPa gauge
    assert (params.static_friction, params.coulomb_friction, params.viscous_friction) == \
        (83.0, 34.0, 78.0)
    assert params.moving_mass == pytest.approx(6.5)
    assert params.encoder_resolution == 1e-5
    for name, payload in zip(PRESETS, (5.8, 10.8, 1.9) * 2):
        p = params.with_preset(name)
        assert p.configuration.payload == payload
        assert p.gravity_force == (0.0 if name.startswith('h') else
                                   pytest.approx(-(payload + 0.7) * 9.81))


def test_linearisation_is_near_the_papers_linear_model(params):
    """(B11): the reconstructed ISO 6358 valve gives n0, d1, d2 near 926.8 / 405.8 / 17.27."""
    lm = linearised_coefficients(params)
    assert lm.null_pressure == pytest.approx(0.57e6, rel=0.01)
    assert lm.n0 == pytest.approx(926.8, rel=0.1)
    assert lm.d1 == pytest.approx(405.8, rel=0.1)
    assert lm.d2 == pytest.approx(17.27, rel=0.3)
    light = linearised_coefficients(params.with_preset('horizontal_1.9kg'))
    assert light.n0 == pytest.approx(lm.n0 * 6.5 / 2.6, rel=1e-6)   # n0 ~ 1 / M


def test_parameter_file_errors_are_reported_together(params):
    data = params.to_dict()
    data['friction']['static'] = -1
    data['configuration']['orientation'] = 'sideways'
    data['cylinder']['bore'] = 'wide'
    with pytest.raises(ParameterError) as exc:
        PneumaticParams.from_dict(data, 'bad.yaml')
    msg = str(exc.value)
    assert 'friction.static' in msg and 'orientation' in msg and 'cylinder.bore' in msg
    data = params.to_dict()
    data['friction']['coulomb'] = 100.0
    with pytest.raises(ParameterError, match='must not exceed friction.static'):
        PneumaticParams.from_dict(data)
    assert PneumaticParams.from_dict(params.to_dict()) == params      # round trip


def test_valve_flow_function_is_continuous_and_monotone(params):
    b, rl = params.critical_ratio, params.laminar_ratio
    r = np.linspace(0, 1, 20001)
    phi = np.array([flow_function(x, b, rl) for x in r])
    assert phi[0] == 1.0 and phi[-1] == 0.0
    assert np.all(np.diff(phi) <= 1e-12)
    assert np.max(np.abs(np.diff(phi))) < 1e-2      # no jump, also at r = b and r = r_lam
    v = params.valve()
    us = np.linspace(-2.5, 2.5, 51)
    for p in (1.5e5, 4e5, 6.5e5):
        fa = [v.fa(u, p) for u in us]
        assert np.all(np.diff(fa) > 0), p             # more spool, more flow into A
        assert all(v.fb(u, p) == pytest.approx(v.fa(-u, p)) for u in us)
    # choked supply edge: flow independent of the chamber pressure below b ps
    assert v.fa(2.5, 1.2e5) == pytest.approx(v.fa(2.5, 2.0e5))
    assert v.fa(0.0, v.null_pressure()) == pytest.approx(0.0, abs=1e-9)


def test_chamber_equations_are_eqs_3_and_4(params):
    """k R T ma' = k pa Aa y' + Aa (ya0 + y) pa' and the mirrored (4), from the kernel's rhs."""
    p = params.vector()
    rng = np.random.default_rng(1)
    for _ in range(20):
        s = np.array([rng.uniform(-0.25, 0.25), rng.uniform(-0.5, 0.5),
                      rng.uniform(2e5, 7e5), rng.uniform(2e5, 7e5), rng.uniform(-2.5, 2.5)])
        d = np.empty(5)
        k.rhs(s, s[4], 0.0, p, d)
        fa, fb = k.valve_flows(s[4], s[2], s[3], p)
        krt = params.krt
        a = params.area
        assert krt * fa == pytest.approx(1.4 * s[2] * a * s[1] + a * (params.length_a + s[0])
                                         * d[2], rel=1e-9)
        assert krt * fb == pytest.approx(-1.4 * s[3] * a * s[1] + a * (params.length_b - s[0])
                                         * d[3], rel=1e-9)
        assert d[4] == pytest.approx(0.0)              # spool at the command: no lag rate


@pytest.mark.parametrize('preset', PRESETS)
def test_equilibrium_holds_in_every_condition(params, preset):
    m = PneumaticCylinder(params.with_preset(preset))
    x0 = m.equilibrium(0.05)
    out = m.simulate(np.full(500, m.hold_command()), x0=x0)
    assert np.all(out[0, :, 0] == 0.05) and np.all(out[0, :, 1] == 0.0)
    assert np.allclose(out[0, -1, 2:4], x0[0, 2:4], rtol=1e-6)


def test_static_friction_holds_below_break_away_and_slides_above(params):
    m = PneumaticCylinder(params)
    x0 = m.equilibrium(0.0)
    held = m.simulate(np.zeros(250), x0=x0, f_ext=80.0)
    assert np.all(held[0, :, 0] == 0.0)                # 80 N < Fsf = 83 N: stuck, no creep
    slid = m.simulate(np.zeros(250), x0=x0, f_ext=90.0)
    assert slid[0, -1, 0] > 1e-4 and slid[0, -1, 1] >= 0
    back = m.simulate(np.zeros(250), x0=x0, f_ext=-90.0)
    assert back[0, -1, 0] < -1e-4


def test_stribeck_velocity_makes_the_sliding_friction_decay_with_speed(params):
    """vs = 0: eq. (6), Fcf + Cvf y' as soon as the slide moves. vs > 0: the break-away level
    at the start of sliding, Fc + (Fs - Fc)/e at y' = vs, the Coulomb level well above vs, in
    both directions; the stuck case is unchanged."""
    p0 = params.vector()
    q = params.replace(stribeck_velocity=0.01).vector()
    fs, fc, cv = 83.0, 34.0, 78.0
    assert k.friction_force(0.01, 0.0, p0) == pytest.approx(fc + cv * 0.01)
    for d in (1.0, -1.0):
        assert k.friction_force(d * 2e-4, 0.0, q) == pytest.approx(d * fs, rel=1e-3)
        assert k.friction_force(d * 0.01, 0.0, q) == pytest.approx(
            d * (fc + (fs - fc) / math.e) + cv * d * 0.01)
        assert k.friction_force(d * 0.1, 0.0, q) == pytest.approx(d * fc + cv * d * 0.1,
                                                                   abs=1e-6)
    assert k.friction_force(0.0, 50.0, q) == k.friction_force(0.0, 50.0, p0) == 50.0
    assert load_pneumatic_params().stribeck_velocity == 0.0       # the packaged model: eq. (6)


def test_vertical_gravity_and_lower_friction(params):
    """Vertical: F_l = -M g; friction scaled by vertical_scale. With the valve at its centre the
    chambers balance, so gravity alone acts: 5.8 kg (63.8 N) is held by 0.8 * 83 = 66 N,
    10.8 kg (112.8 N) slides down."""
    v5 = params.with_preset('vertical_5.8kg')
    assert v5.vector()[k.FSF] == pytest.approx(0.8 * 83.0)
    for preset, moves in (('vertical_5.8kg', False), ('vertical_10.8kg', True)):
        m = PneumaticCylinder(params.with_preset(preset))
        p0 = null_pressures(m.vector[0], 0.0)[0]
        out = m.simulate(np.zeros(100), x0=[0.0, 0.0, p0, p0, 0.0])
        assert (out[0, -1, 0] < -1e-3) == moves, preset


def test_full_valve_drives_to_the_end_stop_and_stays(params):
    m = PneumaticCylinder(params)
    out = m.simulate(np.full(1500, 2.5))
    y = out[0, :, 0]
    assert y[-1] == pytest.approx(0.3, abs=1e-3)        # at the stop, at most 1 mm into it
    assert y.max() < 0.302                              # cushioned: < 2 mm overtravel
    assert np.all(out[0, :, 2:4] >= params.pressure_floor)
    assert np.all(out[0, :, 2:4] <= params.supply_pressure * 1.05)
    peak = np.max(out[0, :, 1])
    assert 0.5 < peak < 3.0                             # m/s, a fast pneumatic slide


def test_spool_lag_is_first_order_at_120_hz(params):
    m = PneumaticCylinder(params)
    x0 = m.equilibrium(0.0)
    out = m.simulate(np.full(10, 1.0), x0=x0)
    tau = 1 / (2 * math.pi * 120.0)
    assert out[0, 1, 4] == pytest.approx(1.0 - math.exp(-2e-3 / tau), rel=1e-3)
    instant = PneumaticCylinder(params.replace(spool_bandwidth=0.0))
    assert instant.simulate(np.full(3, 1.0))[0, -1, 4] == 0.0   # unused state


def test_batch_equals_single_runs(params):
    ps = [params.with_preset(n) for n in ('horizontal_1.9kg', 'vertical_5.8kg',
                                          'horizontal_10.8kg')]
    u = np.sin(np.linspace(0, 6, 300))[None, :] * np.array([[0.2], [0.4], [-0.3]])
    batch = PneumaticCylinder(ps).simulate(u)
    for i, p in enumerate(ps):
        single = PneumaticCylinder(p).simulate(u[i])
        assert np.array_equal(batch[i], single[0])
    step = PneumaticCylinder(ps)
    step.reset()
    for j in range(300):
        step.step(u[:, j])
    assert np.array_equal(step.states, batch[:, -1])


def test_sensors_quantise_and_add_noise(params):
    s = PneumaticSensors.from_params(params, seed=3)
    y, pr = s.measure(np.array([0.0123456, 0.0, 5e5, 4e5, 0.0]))
    assert y == pytest.approx(0.01234, abs=1e-12)
    assert set(pr) == {'chamber_a', 'chamber_b'}
    samples = np.array([s.pressure(5e5) for _ in range(4000)])
    assert samples.std() == pytest.approx(1e3, rel=0.1)
    assert s.pressure(2e6) == params.pressure_range[1]
    quiet = PneumaticSensors.from_params(params, noise=False)
    assert quiet.pressure(5e5) == 5e5


def test_adapter_is_what_the_plant_node_drives(params):
    a = make_adapter('pneumatic_cylinder', params_file=None, preset='vertical_5.8kg',
                     control_period=2e-3, seed=0)
    assert isinstance(a, PneumaticAdapter)
    assert a.command_range == (-2.5, 2.5) and a.interface.namespace == '/pneumatic'
    m = a.measure(0)
    assert m.position == [0.0] and set(m.pressures) == {'chamber_a', 'chamber_b'}
    assert m.effort[0] == pytest.approx(a.params.moving_mass * 9.81, rel=1e-3)  # holds gravity
    a.step(0.0, [1.0])
    assert a.finite() and a.true_state()['chamber_a_pressure'] > 0
    pushed = make_adapter('pneumatic_cylinder', params_file=None, preset='horizontal_5.8kg',
                          control_period=2e-3, seed=0, load='constant:torque=120')
    held = make_adapter('pneumatic_cylinder', params_file=None, preset='horizontal_5.8kg',
                        control_period=2e-3, seed=0, load='constant:torque=60')
    for i in range(100):        # an external force on the slide (N): 120 N breaks it away
        pushed.step(i * 2e-3, [0.0])
        held.step(i * 2e-3, [0.0])
    assert pushed.true_state()['position'] > 1e-3 and held.true_state()['position'] == 0.0
    # test-to-test friction: drawn from the seed when the file asks for it
    spread = params.replace(test_to_test_std=0.05)
    f = [PneumaticAdapter(None, None, 2e-3, seed=s, params=spread).params.friction_factor
         for s in range(20)]
    assert len(set(f)) == 20 and 0.8 < min(f) and max(f) < 1.2
    assert PneumaticAdapter(None, None, 2e-3, seed=4, params=spread).params.friction_factor == f[4]
    assert PneumaticAdapter(None, None, 2e-3, seed=4, params=params).params.friction_factor == 1.0


def test_valve_table_interpolates_the_valve_functions(params):
    v = params.valve()
    t = ValveTable.from_valve(v)
    assert t.flows(0.3, 4e5, 5e5) == pytest.approx((v.fa(0.3, 4e5), v.fb(0.3, 5e5)), rel=0.02)
    edge = params.underlap * params.command_range
    assert edge in t.commands and -edge in t.commands
