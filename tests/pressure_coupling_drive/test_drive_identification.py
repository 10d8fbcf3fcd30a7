"""Identification of the pressure-coupling drive (Ahn, Ho & Do 2011, seed 003) from its
identification experiments.

"Measured" data: the drive with its losses, DCM, flywheel and accumulator parameters off the
nominal file by 10-40 %, run in-process under the identification family's schedule
(:mod:`hydro_controllers.pressure_coupling_drive.identification`: DCM steps, steady-speed grid,
coast-down, accumulator phases) and read through the bench's sensors (12-bit A/D, noise), the
records built with the default topic map's signal names. The identification model, the
window simulator and the output-error estimator are those ``hydro-identify fit`` runs; the fit
here is the estimator's local least squares from the nominal values (the command line adds a
global search before it). Validation: a different manoeuvre (the pump on its own pressure
switch, open-loop DCM voltages against 20 and 50 N m brakes, a reversal).
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from hydro_controllers.pressure_coupling_drive.identification import (
    IdentificationExperiment, Segment, default_schedule, load_config, make)
from hydro_identification.models import ident_model
from hydro_identification.output_error import OutputErrorProblem, fit_percent
from hydro_msgs_py.domain import Measurement, Reference
from hydro_plants.pressure_coupling_drive.model import PressureCouplingDrive
from hydro_plants.pressure_coupling_drive.params import load_drive_params
from hydro_plants.pressure_coupling_drive.sensors import DriveSensors

MACHINE = 'pressure_coupling_drive'
MODEL = ident_model(MACHINE)
PERIOD = 2e-3
# the true drive: each fitted parameter off the nominal file by this factor
FACTORS = {'leakage': 1.4, 'loss_torque': 0.8, 'loss_viscous': 1.25, 'loss_torque_ratio': 0.85,
           'dcm_time_constant': 1.2, 'dcm_gain': 0.9, 'deadzone_positive': 1.2,
           'deadzone_negative': 0.8, 'inertia': 1.1, 'coulomb': 1.2, 'static_friction': 1.4,
           'viscous': 0.85, 'gas_volume': 0.9}
SIGNALS = ('position', 'velocity', 'force', 'hp_pressure', 'lp_pressure', 'command_dcm_voltage',
           'command_pump', 'command_brake_torque', 'torque')


def drive_record(true, duration: float, seed: int = 0, law=None):
    """An in-process record of the drive ``true`` under ``law`` (default: the identification
    experiment), the signals by the default topic map's names (as the recorder's bag reads)."""
    m = PressureCouplingDrive(true, control_period=PERIOD)
    m.reset()
    sens = DriveSensors(true, seed=seed)
    law = law or IdentificationExperiment()
    n = int(round(duration / PERIOD))
    rec = {k: np.empty(n) for k in SIGNALS}
    ref = Reference(0, [0.0], [0.0], [0.0], [0.0])
    p = m.vector[0]
    for k in range(n):
        r = sens.measure(m.states[0], p)
        meas = Measurement(k, [float(m.states[0, 0])], [r['speed']], [r['torque']],
                           {'hp': r['hp_pressure'], 'lp': r['lp_pressure']}, [r['torque']])
        u, pump, brake = law.update(k * PERIOD, meas, ref)
        rec['position'][k] = m.states[0, 0]
        rec['velocity'][k] = r['speed']
        rec['force'][k] = rec['torque'][k] = r['torque']
        rec['hp_pressure'][k], rec['lp_pressure'][k] = r['hp_pressure'], r['lp_pressure']
        rec['command_dcm_voltage'][k] = u
        rec['command_pump'][k] = pump
        rec['command_brake_torque'][k] = brake
        m.step_one(u, pump, brake)
    return SimpleNamespace(period=PERIOD, t=np.arange(n) * PERIOD, values=rec)


class BenchManoeuvre:
    """The validation manoeuvre: P1 on the plant's own pressure switch (-1), open-loop DCM
    voltages against 20 and 50 N m brakes (the paper's brake tests), a reversal, a coast."""

    steps = ((3.0, 2.0, 20.0), (3.0, 3.4, 50.0), (2.0, 1.0, 0.0), (2.5, -1.5, 0.0),
             (2.0, 0.0, 0.0), (3.0, 2.6, 20.0))

    def update(self, t, meas, ref):
        tau = t
        for dur, u, brake in self.steps:
            if tau < dur:
                return [u, -1.0, brake]
            tau -= dur
        return [0.0, -1.0, 0.0]


@pytest.fixture(scope='module')
def nominal():
    return load_drive_params()


@pytest.fixture(scope='module')
def true(nominal):
    return MODEL.with_values(nominal, {k: f * MODEL.param_value(nominal, k)
                                       for k, f in FACTORS.items()})


@pytest.fixture(scope='module')
def fitted(nominal, true):
    """The output-error fit of every default parameter on one schedule (60.9 s)."""
    uni = drive_record(true, default_schedule_period(), seed=1)
    cond = MODEL.condition(uni, nominal)
    sim = MODEL.simulator(nominal, cond, PERIOD, 2.0)
    names = list(MODEL.oe_defaults)
    bounds = []
    for n in names:
        v = MODEL.param_value(nominal, n)
        lo, hi = sorted((MODEL.oe_defaults[n][0] * v, MODEL.oe_defaults[n][1] * v))
        bounds.append((lo, hi))
    prob = OutputErrorProblem(sim, names, bounds, sim.measured(cond['measured']))
    res = prob.fit(np.array([MODEL.param_value(nominal, n) for n in names]),
                   global_search=False, max_nfev=40)
    return res, MODEL.with_values(nominal, res.values())


def default_schedule_period() -> float:
    return sum(s.duration for s in default_schedule())


def test_the_experiment_file_is_the_default_schedule_and_is_validated(tmp_path):
    from hydro_controllers.pressure_coupling_drive import identification as ident
    from pathlib import Path
    packaged = Path(ident.__file__).with_name('params') / 'identification.yaml'
    cfg = load_config('identification', packaged)
    law = make(cfg, PERIOD)
    assert law.schedule == default_schedule()
    labels = {s.label for s in law.schedule}
    assert {'dcm_step', 'grid', 'coast', 'accumulator_charge', 'accumulator_draw'} <= labels
    bad = tmp_path / 'bad.yaml'
    bad.write_text('family: identification\nschedule:\n  - {duration: -1, pump: maybe}\n'
                   'safety: {speed_limit: x}\n')
    with pytest.raises(ValueError) as exc:
        load_config('identification', bad)
    for what in ('schedule[0].duration', 'schedule[0].pump', 'safety.speed_limit'):
        assert what in str(exc.value)
    law.use_channels(('brake_torque', 'dcm_voltage'))
    meas = Measurement(0, [0.0], [200.0], [0.0], {'hp': 195e5, 'lp': 5e5})
    brake, u = law.update(0.0, meas, Reference(0, [0.0], [0.0], [0.0], [0.0]))
    assert u == 0.2 and brake == 80.0                   # safety: brake at its limit above
    assert law.commands(0.0, 0.0, 195e5)[1] == 0.0      # the pump off above 190 bar
    with pytest.raises(ValueError):
        law.use_channels(('dcm_voltage', 'valve'))


def test_the_schedule_covers_the_operating_range(true):
    uni = drive_record(true, default_schedule_period())
    v = uni.values
    assert v['velocity'].max() > 120.0 and v['velocity'].min() < 1.0
    assert v['hp_pressure'].min() < 135e5 and v['hp_pressure'].max() > 170e5
    assert set(np.unique(v['command_pump'])) == {0.0, 1.0}
    assert v['force'].min() < -20.0 and v['force'].max() > 60.0


def test_the_windows_with_the_true_parameters_match_to_the_sensor_noise(true):
    uni = drive_record(true, 12.0, seed=3)
    cond = MODEL.condition(uni, true)
    sim = MODEL.simulator(true, cond, PERIOD, 2.0)
    out = sim.simulate([], np.zeros((1, 0)))
    meas = sim.measured(cond['measured'])
    # the A/D steps and noise: 0.153 rad/s / 0.05, 0.098 N m / 0.2, 6.1 kPa / 20 kPa
    for k, noise in (('velocity', 0.08), ('force', 0.22), ('hp_pressure', 2.2e4)):
        assert np.std(meas[k] - out[k][0]) < noise, k


def test_the_fit_recovers_the_true_parameters(fitted, true):
    res, _ = fitted
    vals = res.values()
    errors = {n: vals[n] / MODEL.param_value(true, n) - 1.0 for n in vals}
    assert max(abs(e) for e in errors.values()) < 0.05, errors


def test_validation_on_another_manoeuvre(fitted, nominal, true):
    _, cal = fitted
    uni = drive_record(true, 15.5, seed=5, law=BenchManoeuvre())
    fits = {}
    for label, params in (('nominal', nominal), ('calibrated', cal)):
        cond = MODEL.condition(uni, params)
        sim = MODEL.simulator(params, cond, PERIOD, 2.0)
        out = sim.simulate([], np.zeros((1, 0)))
        meas = sim.measured(cond['measured'])
        fits[label] = {k: fit_percent(meas[k], out[k][0]) for k in meas}
    assert min(fits['calibrated'].values()) >= 90.0, fits
    assert all(fits['calibrated'][k] >= fits['nominal'][k] - 0.5 for k in fits['nominal']), fits


def test_a_segment_holds_its_speed_with_the_brake():
    law = IdentificationExperiment([Segment(5.0, u=2.0, hold=60.0)])
    assert law.commands(0.0, 50.0, 140e5)[2] == 0.0
    assert law.commands(0.0, 64.0, 140e5)[2] == pytest.approx(20.0)


def test_the_break_away_ramps_hold_the_flywheel_at_rest_then_follow_the_shaft_torque(tmp_path):
    """The schedule's break-away segments: braked to rest, the voltage found by integral
    action makes the measured shaft torque follow its ramp (whatever the dead-zone: a drive
    with twice the nominal one), the flywheel starts from rest and moves each way; a larger
    static friction Ts holds it at rest longer."""
    from hydro_controllers.pressure_coupling_drive.identification import Segment, break_away
    nominal = load_drive_params()
    segs = [Segment(2.0, u=0.0, brake=80.0, label='stop')] + break_away()
    ends = np.cumsum([s.duration for s in segs])
    starts = {}
    for ts in (1.5, 4.0):
        true = MODEL.with_values(nominal, {'static_friction': ts, 'deadzone_positive': 0.6,
                                           'deadzone_negative': -0.6})
        uni = drive_record(true, float(ends[-1]), seed=3,
                           law=IdentificationExperiment(segs))
        v, torque = uni.values['velocity'], uni.values['force']
        for i in (2, 4):                          # the forward and the backward ramp
            k0, k1 = int(ends[i - 1] / PERIOD), int(ends[i] / PERIOD) - 1
            sign = 1.0 if segs[i].torque_end > 0 else -1.0
            assert abs(v[k0 + 5]) < 0.2, v[k0 + 5]                  # starts from rest
            tail = torque[k1 - 50:k1].mean()                       # the ramp followed
            assert tail == pytest.approx(segs[i].torque_end, abs=0.6), tail
            assert sign * v[k1] > 1.0, v[k1]                       # and it broke away
            moving = np.nonzero(sign * v[k0:k1] > 0.5)[0]
            starts[(ts, i)] = moving[0] * PERIOD
    for i in (2, 4):
        assert starts[(4.0, i)] > starts[(1.5, i)] + 1.0, starts
    bad = tmp_path / 'both.yaml'
    bad.write_text('family: identification\nschedule:\n'
                   '  - {duration: 2, u: 0.2, u_end: 0.4, torque_end: 3}\n')
    with pytest.raises(ValueError, match='exclude each other'):
        load_config('identification', bad)
