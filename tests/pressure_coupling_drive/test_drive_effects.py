"""The pressure-coupling drive's effects catalogue (Ahn, Ho & Do 2011, seed 003): every effect is
an entry of the parameter vector, neutral is the paper's model bit for bit, each effect changes
what its signature says, and an effect declared ``same_as`` a base parameter is exactly that
change."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml

from hydro_plants.paramfile import ParameterError
from hydro_plants.pressure_coupling_drive import kernels as K
from hydro_plants.pressure_coupling_drive.effects import EFFECTS, MAX_DELAY
from hydro_plants.pressure_coupling_drive.model import PressureCouplingDrive
from hydro_plants.pressure_coupling_drive.params import (EFFECT_FIELDS, INDEX, SPEC,
                                                         DriveParams, load_drive_params)
from hydro_plants.pressure_coupling_drive.sensors import DriveSensors

LIB = {e.name: e for e in EFFECTS}
REQUIRED = ('stribeck_friction', 'coulomb_friction', 'viscous_friction', 'dcm_deadzone',
            'dcm_delay', 'volumetric_leakage', 'torque_loss', 'brake_torque_offset',
            'sensor_bias', 'accumulator_precharge')
DT = 2e-3
N = 2000


@pytest.fixture(scope='module')
def nominal() -> DriveParams:
    return load_drive_params()


def manoeuvre():
    """4 s: DCM steps up, down and reversed, a 10 N m brake for 0.5 s, the pump automatic."""
    t = np.arange(N) * DT
    u = np.where(t > 0.2, 2.0, 0.0) + np.where(t > 1.0, 1.5, 0.0) - np.where(t > 2.5, 5.0, 0.0)
    brake = np.where((t > 1.5) & (t < 2.0), 10.0, 0.0)
    return u, brake


def with_effect(p: DriveParams, name: str, **values) -> DriveParams:
    e = LIB[name]
    vals = {q.name: q.neutral for q in e.parameters}
    vals.update(values)
    return dataclasses.replace(p, effects={**p.effects, name: vals})


def run(p: DriveParams) -> np.ndarray:
    u, brake = manoeuvre()
    return PressureCouplingDrive(p).simulate(u, brake=brake)[0]


def test_the_catalogue_has_every_effect_with_sizes_resolutions_and_sources():
    assert set(REQUIRED) <= set(LIB)
    for e in EFFECTS:
        assert e.location and e.physics and e.signature, e.name
        assert 'Ahn et al. 2011' in e.physics or 'Fraden' in e.physics, e.name
        for q in e.size_parameters:
            lo, hi = q.bounds
            assert lo <= q.neutral <= hi and lo <= q.typical <= hi, (e.name, q.name)
            assert q.resolution > 0.0, (e.name, q.name)
            assert abs(q.typical - q.neutral) > 5 * q.resolution, (e.name, q.name)
        for base in e.same_as:
            assert base in SPEC.recalibration(), (e.name, base)
    # every effect parameter is a vector entry after the base entries (no base index moved)
    assert EFFECT_FIELDS == tuple(q.field for e in EFFECTS for q in e.parameters)
    assert min(INDEX[f] for f in EFFECT_FIELDS) == INDEX['pump_on_pressure'] + 1
    assert MAX_DELAY == LIB['dcm_delay'].size.bounds[1]


def test_the_installed_plugin_serves_this_catalogue():
    from hydro_plants.effects import effects_for
    try:
        lib = effects_for('pressure_coupling_drive')
    except Exception as exc:      # the plug-in not installed yet
        pytest.skip(f'the drive plug-in is not installed: {exc}')
    assert tuple(lib.values()) == EFFECTS


def test_effects_in_the_parameter_file_round_trip_and_are_validated(nominal):
    data = nominal.to_dict()
    assert 'effects' not in data                    # none on: the paper's model
    data['effects'] = {'dcm_delay': {'delay': 0.02}, 'sensor_bias': {'torque': 0.4}}
    p = DriveParams.from_dict(yaml.safe_load(yaml.safe_dump(data)))
    assert p.active_effects == {'dcm_delay': {'delay': 0.02},
                                'sensor_bias': {'speed': 0.0, 'torque': 0.4, 'pressure': 0.0}}
    assert p.vector()[INDEX['dcm_delay.delay']] == 0.02
    assert DriveParams.from_dict(p.to_dict()) == p
    for bad, what in (({'dcm_delay': {'delay': 0.5}}, 'dcm_delay.delay'),
                      ({'no_such_effect': {}}, 'no_such_effect'),
                      ({'sensor_bias': {'gain': 0.1}}, 'sensor_bias.gain')):
        with pytest.raises(ParameterError, match=what.replace('.', r'\.')):
            DriveParams.from_dict({**nominal.to_dict(), 'effects': bad})


def test_every_effect_at_neutral_is_the_nominal_model_bit_for_bit(nominal):
    """All effects named at their neutral values: the same states (simulate and step_one) and
    the same readings as the file without effects."""
    neutral = dataclasses.replace(nominal, effects={
        e.name: {q.name: q.neutral for q in e.parameters} for e in EFFECTS})
    assert np.array_equal(run(neutral), run(nominal))
    u, brake = manoeuvre()
    a, b = PressureCouplingDrive(nominal), PressureCouplingDrive(neutral)
    a.reset(), b.reset()
    sa, sb = DriveSensors(nominal, seed=4), DriveSensors(neutral, seed=4)
    for k in range(0, N, 7):
        a.step_one(u[k], -1.0, brake[k])
        b.step_one(u[k], -1.0, brake[k])
        assert np.array_equal(a.states, b.states)
        assert sa.measure(a.states[0], a.vector[0]) == sb.measure(b.states[0], b.vector[0])


@pytest.mark.parametrize('name', sorted(set(LIB) - {'sensor_bias'}))
def test_each_effect_changes_the_motion(nominal, name):
    e = LIB[name]
    on = with_effect(nominal, name, **{q.name: q.typical for q in e.size_parameters})
    assert not np.array_equal(run(on), run(nominal))


ADDITIVE = {'coulomb_friction': ('coulomb', 'static_friction'),
            'stribeck_friction': ('static_friction',), 'viscous_friction': ('viscous',),
            'volumetric_leakage': ('leakage',), 'torque_loss': ('loss_torque',)}


@pytest.mark.parametrize('name', sorted(ADDITIVE))
def test_an_extra_amount_is_exactly_the_base_change(nominal, name):
    """(a Coulomb rise lifts the break-away level with it: Tc and Ts by the same amount, so
    the re-calibrated file keeps Tc <= Ts)"""
    e = LIB[name]
    assert e.same_as == ADDITIVE[name]
    on = with_effect(nominal, name, **{e.size.name: e.size.typical})
    changed = nominal.replace(**{b: getattr(nominal, b) + e.size.typical
                                 for b in ADDITIVE[name]})
    assert not changed.problems()
    assert np.array_equal(run(on), run(changed))


def test_the_deadzone_width_is_exactly_both_break_points_moved(nominal):
    w = 0.2
    on = with_effect(nominal, 'dcm_deadzone', width=w)
    changed = nominal.replace(deadzone_positive=nominal.deadzone_positive + w,
                              deadzone_negative=nominal.deadzone_negative - w)
    assert np.array_equal(run(on), run(changed))
    p = on.vector()
    assert K.deadzone(0.49, p) == 0.0 and K.deadzone(-0.49, p) == 0.0
    assert K.deadzone(1.5, p) == pytest.approx(1.0) and K.deadzone(-1.5, p) == \
        pytest.approx(-1.0)


def test_a_precharge_change_is_a_gas_volume_change_of_the_same_pressures(nominal):
    """ps(V) = p0 (V0/V)^n: p0 (1 + c) gives the pressures of V0 (1 + c)^(1/n) (module doc of
    the catalogue), while the accumulator holds gas."""
    c = -0.1
    on = with_effect(nominal, 'accumulator_precharge', change=c)
    changed = nominal.replace(gas_volume=nominal.gas_volume * (1 + c) ** (
        1 / nominal.polytropic_exponent))
    a = PressureCouplingDrive(on).outputs(run(on)[None])
    b = PressureCouplingDrive(changed).outputs(run(changed)[None])
    for key in ('hp_pressure', 'speed', 'shaft_torque'):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-9, atol=1e-9)
    assert LIB['accumulator_precharge'].same_as == ('gas_volume',)


def test_the_dcm_delay_shifts_the_response_by_the_dead_time(nominal):
    td = 0.03                                       # 15 periods
    on = with_effect(nominal, 'dcm_delay', delay=td)
    x_on, x_nom = run(on), run(nominal)
    shift = int(round(td / DT))
    np.testing.assert_allclose(x_on[shift:, K.BETA], x_nom[:-shift, K.BETA], atol=1e-9)
    # continuous in the delay (the substep's mean where the delayed command changes in it)
    betas = [run(with_effect(nominal, 'dcm_delay', delay=d))[300, K.BETA]
             for d in (0.0301, 0.03015, 0.0302)]
    assert betas[0] > betas[1] > betas[2]
    # step_one keeps the command history: the same as simulate
    m = PressureCouplingDrive(on)
    m.reset()
    u, brake = manoeuvre()
    for k in range(400):
        m.step_one(u[k], -1.0, brake[k])
    assert np.array_equal(m.states[0], x_on[400])


def test_the_brake_offset_acts_only_while_the_brake_is_commanded(nominal):
    on = with_effect(nominal, 'brake_torque_offset', offset=3.0, gain=0.1)
    p = on.vector()
    assert K.brake_torque(0.0, p) == 0.0
    assert K.brake_torque(10.0, p) == pytest.approx(14.0)
    assert K.brake_torque(1.0, with_effect(nominal, 'brake_torque_offset',
                                           offset=-3.0).vector()) == 0.0
    x_on, x_nom = run(on), run(nominal)
    before = int(1.5 / DT)                          # the brake starts at 1.5 s
    assert np.array_equal(x_on[:before], x_nom[:before])
    assert x_on[int(2.0 / DT), K.W] < x_nom[int(2.0 / DT), K.W] - 0.1


def test_the_sensor_offsets_act_on_the_readings_only(nominal):
    exact = nominal.replace(adc_bits=0)
    on = with_effect(exact, 'sensor_bias', speed=0.5, torque=-0.4, pressure=1e5)
    assert np.array_equal(run(on), run(exact))
    state = run(exact)[1500]
    a = DriveSensors(exact, noise=False).measure(state, exact.vector())
    b = DriveSensors(on, noise=False).measure(state, on.vector())
    assert b['speed'] == pytest.approx(a['speed'] + 0.5)
    assert b['torque'] == pytest.approx(a['torque'] - 0.4)
    assert b['hp_pressure'] == pytest.approx(a['hp_pressure'] + 1e5)
    assert b['lp_pressure'] == a['lp_pressure'] and b['flow'] == a['flow']
    assert math.isfinite(b['speed'])
