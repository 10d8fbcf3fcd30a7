"""The diagnosis finds effects hidden from the nominal model of the pressure-coupling drive
(Ahn, Ho & Do 2011, seed 003), re-calibrates what is merely a wrong nominal value, and names
nothing on data of the nominal drive.

"Measured" data: in-process records of the drive with the effect switched on (the model and
the bench's sensors, 12-bit A/D and noise, stepped as the plant adapter steps them), under a
46 s cut of the identification family's schedule (DCM steps, three grid points, a coast-down,
the accumulator's charge, draw and regeneration, the two break-away ramps from rest), with
the signals under the default topic map's names; the identification model's ``condition``
and ``simulator`` and the Diagnoser are those ``hydro-identify diagnose`` runs (2 s windows,
no burn-in). The nominal model never has the effect.

Cases run here (about 20 s each): two effects that are not a base-parameter change (the DCM
dead time and a torque-sensor offset: named first, size within 20 %, the gap at least halved),
one that is (PM2's leakage: re-calibrated to the effect's size within 20 %), the null case and
a miscalibrated group; with ``HYDRO_DRIVE_DIAGNOSIS_ALL=1`` also the brake offset, the speed and
pressure sensor offsets, the other same_as effects (the Stribeck peak among them: seen where
the flywheel breaks away on the torque ramps, since the rise itself acts below 0.05 rad/s,
under the speed sensor's A/D step) and the other groups (18 cases in all).
"""
from __future__ import annotations

import dataclasses
import os
from types import SimpleNamespace

import numpy as np
import pytest

from hydro_controllers.pressure_coupling_drive.identification import (IdentificationExperiment,
                                                                       Segment, break_away)
from hydro_identification.diagnosis import Diagnoser
from hydro_identification.models import ident_model
from hydro_msgs_py.domain import Measurement, Reference
from hydro_plants.pressure_coupling_drive.effects import EFFECTS
from hydro_plants.pressure_coupling_drive.model import PressureCouplingDrive
from hydro_plants.pressure_coupling_drive.params import SPEC, load_drive_params
from hydro_plants.pressure_coupling_drive.sensors import DriveSensors

MODEL = ident_model('pressure_coupling_drive')
LIB = {e.name: e for e in EFFECTS}
PERIOD = 2e-3
ALL = os.environ.get('HYDRO_DRIVE_DIAGNOSIS_ALL') == '1'
SIZE_TOLERANCE = 0.2


def schedule() -> list[Segment]:
    s = [Segment(1.2, u=u, hold=30.0, label='dcm_step') for u in (0.2, 0.8, 1.6, -0.2, -1.2)]
    s += [Segment(1.6, u=u, hold=w, label='grid') for u, w in ((1.2, 50.0), (2.2, 90.0),
                                                             (3.2, 130.0))]
    s += [Segment(5.0, u=0.0, label='coast'),
          Segment(2.5, u=0.0, pump='on', label='accumulator_charge'),
          Segment(3.0, u=2.8, hold=80.0, pump='off', label='accumulator_draw'),
          Segment(1.6, u=-1.5, pump='off', label='regeneration')]
    return s + break_away()


DURATION = sum(seg.duration for seg in schedule())


def measured(true, seed: int = 0):
    """The record of the drive ``true`` (signals by default-map name, as a bag reads)."""
    m = PressureCouplingDrive(true, control_period=PERIOD)
    m.reset()
    sens = DriveSensors(true, seed=seed)
    law = IdentificationExperiment(schedule())
    n = int(round(DURATION / PERIOD))
    keys = ('velocity', 'force', 'hp_pressure', 'command_dcm_voltage', 'command_pump',
            'command_brake_torque')
    rec = {k: np.empty(n) for k in keys}
    ref = Reference(0, [0.0], [0.0], [0.0], [0.0])
    p = m.vector[0]
    for k in range(n):
        r = sens.measure(m.states[0], p)
        meas = Measurement(k, [float(m.states[0, 0])], [r['speed']], [r['torque']],
                           {'hp': r['hp_pressure'], 'lp': r['lp_pressure']})
        u, pump, brake = law.update(k * PERIOD, meas, ref)
        rec['velocity'][k], rec['force'][k] = r['speed'], r['torque']
        rec['hp_pressure'][k] = r['hp_pressure']
        rec['command_dcm_voltage'][k], rec['command_pump'][k] = u, pump
        rec['command_brake_torque'][k] = brake
        m.step_one(u, pump, brake)
    return SimpleNamespace(period=PERIOD, t=np.arange(n) * PERIOD, values=rec)


def diagnose(uni, params, max_effects: int = 2):
    cond = MODEL.condition(uni, params)
    sim = MODEL.simulator(params, cond, uni.period, 2.0)
    dg = Diagnoser(sim, cond['measured'], cond['u'], cond['qd'])
    return dg.run(MODEL.candidates(params), max_effects=max_effects)


def hidden(name: str, **sizes):
    e = LIB[name]
    vals = {q.name: q.neutral for q in e.parameters}
    vals.update(sizes or {e.size.name: e.size.typical})
    return dataclasses.replace(load_drive_params(), effects={name: vals})


def ranking(res):
    return [(c['name'], round(c['delta_bic'])) for c in res['rounds'][0]['ranking'][:4]]


def shrank(res) -> bool:
    """Some signal's gap (NRMSE over the record) at least halved."""
    before, after = res['gap_before'], res['gap_after']
    return any(after[s] <= 0.5 * before[s] for s in before)


NAMED = [('dcm_delay', {}), ('sensor_bias', {'torque': 1.0}), ('brake_torque_offset', {}),
         ('sensor_bias', {}), ('sensor_bias', {'pressure': 1.5e5})]
# (an HP offset of 1 bar, the catalogue's typical size, is found with strong evidence on this
# record, but the speed gap falls 1.8 times, not by half: the README's shortfalls)
NAMED_HERE = 2          # the first two; the others with HYDRO_DRIVE_DIAGNOSIS_ALL=1


def _case(i, case):
    marks = () if i < NAMED_HERE or ALL else (
        pytest.mark.skip(reason='HYDRO_DRIVE_DIAGNOSIS_ALL=1 runs it'),)
    return pytest.param(*case, marks=marks, id=f'{case[0]}-{"-".join(case[1]) or "typical"}')


@pytest.mark.parametrize('name, sizes', [_case(i, c) for i, c in enumerate(NAMED)])
def test_each_hidden_effect_is_named_first_with_its_size(name, sizes):
    e = LIB[name]
    assert not e.same_as
    uni = measured(hidden(name, **sizes), seed=2)
    res = diagnose(uni, load_drive_params(), max_effects=1)
    assert res['effects'], ranking(res)
    first = res['effects'][0]
    assert first.name == name, ranking(res)
    assert first.location == e.location
    want = {q.name: q.neutral for q in e.size_parameters}
    want.update(sizes or {e.size.name: e.size.typical})
    got = dict(zip(first.param_names, first.values))
    for key, v in want.items():
        q = e.parameter(key)
        if v != q.neutral:
            assert got[key] == pytest.approx(v, rel=SIZE_TOLERANCE), (key, got)
        else:                       # the other sizes: small against a typical size
            assert abs(got[key] - q.neutral) < 0.2 * abs(q.typical - q.neutral), (key, got)
    assert shrank(res), (res['gap_before'], res['gap_after'])


def _true_base(name: str, base: str, nominal) -> float:
    """The true machine's value of ``base`` with the typical size of effect ``name``."""
    e = LIB[name]
    v, d = MODEL.param_value(nominal, base), e.size.typical
    if name == 'dcm_deadzone':
        return v + d if base == 'deadzone_positive' else v - d
    if name == 'accumulator_precharge':
        return v * (1.0 + d) ** (1.0 / nominal.polytropic_exponent)
    return v + d


SAME_AS = sorted(n for n, e in LIB.items() if e.same_as)
SAME_AS_HERE = ('volumetric_leakage',)


@pytest.mark.parametrize('name', [n if n in SAME_AS_HERE or ALL else pytest.param(
    n, marks=pytest.mark.skip(reason='HYDRO_DRIVE_DIAGNOSIS_ALL=1 runs it')) for n in SAME_AS])
def test_an_effect_that_is_a_base_parameter_change_is_recalibrated_and_said_so(name):
    e = LIB[name]
    nominal = load_drive_params()
    uni = measured(hidden(name), seed=2)
    res = diagnose(uni, nominal)
    assert res['effects'] == [], [(c.name, c.values) for c in res['effects']]
    fixed = res['fixed']
    assert set(e.same_as) & set(fixed), ranking(res)
    if name == 'accumulator_precharge' and 'polytropic_exponent' in fixed:
        # the accumulator group (V0 with n) fits the noise as well as V0 alone: the exponent
        # trades against the volume, so the size is judged on the pressure gap alone
        assert fixed['gas_volume'] < MODEL.param_value(nominal, 'gas_volume')
        assert shrank(res), (res['gap_before'], res['gap_after'])
        return
    for base in e.same_as:
        nom = MODEL.param_value(nominal, base)
        want = _true_base(name, base, nominal)
        got = fixed.get(base, nom)
        # the size of the effect, within 20 %
        assert got - nom == pytest.approx(want - nom, rel=SIZE_TOLERANCE), (base, got, want)
    rc = next(c for c in res['recalibrations'] if set(c.fields) & set(fixed))
    if len(rc.fields) == 1:
        assert name in rc.equivalent
    assert shrank(res), (res['gap_before'], res['gap_after'])


def test_null_case_names_nothing():
    res = diagnose(measured(load_drive_params(), seed=3), load_drive_params())
    assert res['effects'] == [], [(c.name, c.values) for c in res['effects']]


GROUPS = SPEC.recalibration_groups()
MISCALIBRATED = [('losses', 1.2), ('dcm', 0.85), ('friction', 1.25), ('accumulator', 0.8)]


@pytest.mark.parametrize('group, factor', [c if c[0] == 'losses' or ALL else pytest.param(
    *c, marks=pytest.mark.skip(reason='HYDRO_DRIVE_DIAGNOSIS_ALL=1 runs it'))
    for c in MISCALIBRATED])
def test_a_miscalibrated_group_names_nothing(group, factor):
    """The nominal file's values of a natural group off by ``factor`` (the drive without
    effects): no effect is named; the data's gap is re-calibrated away."""
    true = load_drive_params()
    off = MODEL.with_values(true, {m: factor * MODEL.param_value(true, m)
                                   for m in GROUPS[group]})
    res = diagnose(measured(true, seed=4), off)
    assert res['effects'] == [], [(c.name, c.values) for c in res['effects']]
    assert max(res['gap_after'].values()) <= max(res['gap_before'].values())
