"""The pressure-coupling drive's controller families (Ahn, Ho & Do 2011, seed 003): PID, SMC
and AFSMC follow a speed step in closed loop with the model and its sensors, the bench
program switches the pump at 125/150 bar of the measured pressure and runs the brake
schedule, channels are chosen and ordered by ``use_channels``, parameter files are checked,
non-finite measurements give no NaN, and the AFSMC adapts as (D23)-(D24) say."""
from __future__ import annotations

import inspect
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from hydro_msgs_py.domain import Measurement, Reference
from hydro_controllers.pressure_coupling_drive import bench as bench_mod
from hydro_controllers.pressure_coupling_drive import families as fam
from hydro_controllers.pressure_coupling_drive import laws
from hydro_plants.pressure_coupling_drive import PressureCouplingDrive, load_drive_params
from hydro_plants.pressure_coupling_drive.sensors import DriveSensors

BAR = 1e5
RPM = 2.0 * math.pi / 60.0
TS = 0.002
PARAMS_DIR = Path(fam.__file__).parent / 'params'


def controller(family: str, overrides=None):
    cfg = fam.load_config(family, PARAMS_DIR / f'{family}.yaml', overrides)
    return fam.make(cfg, TS)


def step_reference(level_rpm: float, rise: float = 1.0):
    """0 -> level_rpm with a cosine ramp over ``rise`` s: (w_d, w_d', w_d'') in rpm."""
    def ref(t: float) -> tuple[float, float, float]:
        if t >= rise:
            return level_rpm, 0.0, 0.0
        x = math.pi * t / rise
        return (level_rpm * (1 - math.cos(x)) / 2, level_rpm * math.pi / (2 * rise) * math.sin(x),
                level_rpm * (math.pi / rise) ** 2 / 2 * math.cos(x))
    return ref


def closed_loop(law, duration: float, ref, noise: bool = True, seed: int = 1):
    """Run ``law`` (all three channels) against the model with the bench's sensors for
    ``duration`` s; returns time, the true speed (rpm), the reference (rpm), the commands
    (N, 3) and the true HP pressure (Pa)."""
    p = load_drive_params()
    model = PressureCouplingDrive(p, control_period=TS)
    model.reset()
    sensors = DriveSensors(p, seed=seed, noise=noise)
    n = int(round(duration / TS))
    t = np.arange(n) * TS
    speed = np.zeros(n)
    wref = np.zeros(n)
    cmd = np.zeros((n, 3))
    ps = np.zeros(n)
    for i in range(n):
        r = sensors.measure(model.states[0], model.vector[0])
        meas = Measurement(i, [float(model.states[0, 0])], [r['speed']], [r['torque']],
                           {'hp': r['hp_pressure'], 'lp': r['lp_pressure']}, [r['torque']])
        wd, wd1, wd2 = ref(t[i])
        out = law.update(t[i], meas, Reference(i, [0.0], [wd * RPM], [wd1 * RPM], [wd2 * RPM]))
        assert all(math.isfinite(x) for x in out)
        model.step_one(out[0], out[1], out[2])
        cmd[i] = out
        wref[i] = wd
        speed[i] = model.states[0, 1] / RPM
        ps[i] = model.outputs()['hp_pressure'][0]
    return t, speed, wref, cmd, ps


def meas_at(speed_rpm=300.0, torque=5.0, hp=140 * BAR, lp=5 * BAR, stamp=0):
    return Measurement(stamp, [0.0], [speed_rpm * RPM], [torque], {'hp': hp, 'lp': lp},
                       [torque])


def ref_at(speed_rpm=300.0, stamp=0):
    return Reference(stamp, [0.0], [speed_rpm * RPM], [0.0], [0.0])


# --- closed loop -----------------------------------------------------------------------------

# 300 rpm step (1 s cosine ramp); the steady error is the mean and the RMS of w_d - w over the
# last 2 s of the run. Measured on this model with its sensors (noise seed 1): the PID's integral
# (KI = 0.0005 V/(rpm s)) is slow, 27.6 rpm off at 6-8 s, 5.1 rpm at 18-20 s, 1.9 rpm at 28-30 s,
# so it runs 20 s; SMC 1.2 rpm at 6-8 s (the boundary layer's offset: the nominal model misses
# the dead-zone and the losses); AFSMC 0.01 rpm mean, 0.15 rpm RMS (after a first-step
# overshoot to 329 rpm while theta learns from its random start).
STEP_RUNS = {'pid': (20.0, 8.0), 'smc': (8.0, 3.0), 'afsmc': (8.0, 1.0)}


@pytest.mark.parametrize('family', ['pid', 'smc', 'afsmc'])
def test_each_family_follows_a_300_rpm_step(family):
    duration, limit = STEP_RUNS[family]
    law = controller(family)
    t, w, wd, cmd, ps = closed_loop(law, duration, step_reference(300.0))
    tail = t >= duration - 2.0
    err = wd[tail] - w[tail]
    assert abs(err.mean()) < limit, (family, err.mean())
    assert np.sqrt(np.mean(err ** 2)) < limit + 0.5
    assert np.all(np.abs(cmd[:, 0]) <= 10.0)
    assert w.max() < 400.0                       # no runaway overshoot
    # the bench program ran beside the speed law: the pump is 0/1, no brake by default
    assert set(np.unique(cmd[:, 1])) <= {0.0, 1.0} and np.all(cmd[:, 2] == 0.0)


def test_the_sliding_mode_laws_beat_the_papers_pid_on_the_step():
    errs = {}
    for family in ('pid', 'smc', 'afsmc'):
        t, w, wd, *_ = closed_loop(controller(family), 6.0, step_reference(300.0))
        errs[family] = float(np.sqrt(np.mean((wd - w) ** 2)))
    assert errs['smc'] < errs['pid'] and errs['afsmc'] < errs['pid'], errs


# --- bench program ---------------------------------------------------------------------------

def test_the_pump_switches_at_125_and_150_bar_of_the_measured_pressure():
    law = controller('bench')
    assert law.channels == ('pump', 'brake_torque')
    seq = [140, 149.9, 150.0, 149.0, 130.0, 125.1, 125.0, 126.0, 149.99, 150.5, 140.0]
    out = [law.update(0.002 * i, meas_at(hp=p * BAR), ref_at())[0] for i, p in enumerate(seq)]
    assert out == [1, 1, 0, 0, 0, 0, 1, 1, 1, 0, 0]
    assert law.diagnostics()['pump_switches'] == 3.0
    law.reset()         # first reading at or above 150 bar: the latch starts off
    assert law.update(0.0, meas_at(hp=160 * BAR), ref_at())[0] == 0.0
    assert law.update(0.002, meas_at(hp=140 * BAR), ref_at())[0] == 0.0
    forced = controller('bench', {'bench': {'pump': {'initial': 'off'}}})
    assert forced.update(0.0, meas_at(hp=130 * BAR), ref_at())[0] == 0.0
    plant = controller('bench', {'bench': {'pump': {'mode': 'plant'}}})
    assert plant.update(0.0, meas_at(hp=130 * BAR), ref_at())[0] == -1.0


def test_a_nan_pressure_keeps_the_pump_latch():
    law = controller('bench')
    assert law.update(0.0, meas_at(hp=130 * BAR), ref_at())[0] == 1.0
    assert law.update(0.002, meas_at(hp=math.nan), ref_at())[0] == 1.0
    assert law.diagnostics()['hp_nonfinite'] == 1.0


def test_the_pump_cycle_in_closed_loop_stays_within_the_hysteresis():
    # 900 rpm against a 50 N m brake from 2 s: PM2 draws about 0.4 L/s, P1 gives 1.26 L/s
    law = controller('smc', {'bench': {'brake': [{'torque': 50.0, 'start': 2.0}]}})
    t, w, wd, cmd, ps = closed_loop(law, 14.0, step_reference(900.0))
    pump = cmd[:, 1]
    assert np.any(pump == 0.0) and np.any(pump == 1.0)
    on = np.flatnonzero(np.diff(pump) > 0) + 1
    off = np.flatnonzero(np.diff(pump) < 0) + 1
    assert len(off) >= 1 and len(on) >= 1
    # switched on the measured pressure (noise 0.2 bar, A/D step 0.06 bar): the true pressure at
    # the switching periods lies within 1 bar of the thresholds
    assert np.all(np.abs(ps[off - 1] - 150 * BAR) < 1 * BAR)
    assert np.all(np.abs(ps[on - 1] - 125 * BAR) < 1 * BAR)
    assert ps.max() < 151 * BAR and ps[200:].min() > 124 * BAR


def test_the_brake_schedule():
    law = controller('bench', {'bench': {'brake': [{'torque': 50.0, 'start': 35.0,
                                                    'stop': 50.0},
                                                   {'torque': 20.0, 'start': 60.0}]}})
    times = [0.0, 34.998, 35.0, 49.998, 50.0, 59.0, 60.0, 1e4]
    out = [law.update(tt, meas_at(), ref_at())[1] for tt in times]
    assert out == [0.0, 0.0, 50.0, 50.0, 0.0, 0.0, 20.0, 20.0]


# --- channels --------------------------------------------------------------------------------

def test_use_channels_selects_and_orders_the_outputs():
    law = controller('smc')
    m, r = meas_at(speed_rpm=250.0, hp=130 * BAR), ref_at(300.0)
    full = law.update(0.0, m, r)
    assert len(full) == 3 and full[1] == 1.0 and full[2] == 0.0
    law.reset()
    law.use_channels(('brake_torque', 'dcm_voltage'))
    assert law.update(0.0, m, r) == [full[2], full[0]]
    law.reset()
    law.use_channels(('dcm_voltage',))
    assert law.update(0.0, m, r) == [full[0]]
    assert 'pump_latch' not in law.diagnostics() and 's' in law.diagnostics()
    law.use_channels(('pump',))
    assert law.update(0.0, m, r) == [1.0]
    assert 's' not in law.diagnostics()
    for bad, what in ((('bogus',), 'unknown channel'), (('pump', 'pump'), 'named twice'),
                      ((), 'no channel')):
        with pytest.raises(ValueError, match=what):
            law.use_channels(bad)
    bench = controller('bench')
    with pytest.raises(ValueError, match='unknown channel.*dcm_voltage'):
        bench.use_channels(('dcm_voltage', 'pump', 'brake_torque'))
    bench.use_channels(('brake_torque', 'pump'))
    assert bench.update(0.0, m, r) == [0.0, 1.0]


# --- parameter files -------------------------------------------------------------------------

def test_the_packaged_files_hold_the_papers_gains():
    pid = fam.load_config('pid', PARAMS_DIR / 'pid.yaml')['gains']
    assert (pid['kp'], pid['ki'], pid['kd']) == (0.0045, 0.0005, 0.00009)
    af = fam.load_config('afsmc', PARAMS_DIR / 'afsmc.yaml')
    assert (af['gains']['c1'], af['gains']['gamma1'], af['gains']['gamma2'],
            af['gains']['phi']) == (3.75, 16.0, 0.2, 50.0)
    assert af['fuzzy']['reaching_singletons'] == [0.25, 0.6, 0.8, 0.92, 1.0]
    smc = fam.load_config('smc', PARAMS_DIR / 'smc.yaml')
    assert smc['nominal_model']['pressure_difference'] == 140 * BAR
    assert smc['bench']['pump']['on_pressure'] == 125 * BAR
    assert smc['bench']['pump']['off_pressure'] == 150 * BAR
    model = controller('smc').speed.model                 # g' from the nominal plant file
    g = 140e5 * 55e-6 / (2 * math.pi) / 3.4 / (2.5 * 0.3) / RPM
    assert model.g(140 * BAR) == pytest.approx(g, rel=1e-9)


def test_every_problem_of_a_file_in_one_error(tmp_path):
    data = yaml.safe_load((PARAMS_DIR / 'afsmc.yaml').read_text())
    data['gains'].pop('gamma1')
    data['gains']['c1'] = 'fast'
    data['gains']['bogus'] = 1.0
    data['law']['reaching_sign'] = 'tanh'
    data['fuzzy']['reaching_singletons'] = [0.25, 0.6]
    data['bench']['pump']['on_pressure'] = 160e5
    data['bench']['brake'] = [{'torque': 300.0, 'start': 1.0, 'stop': 0.5},
                              {'torque': 'x', 'start': 2.0}]
    data['extra'] = {}
    f = tmp_path / 'bad.yaml'
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError) as err:
        fam.load_config('afsmc', f)
    msg = str(err.value)
    for part in ('gains.gamma1: missing', "gains.c1: 'fast' is not a number",
                 'gains.bogus: unknown', "law.reaching_sign: 'tanh' is not one of",
                 'fuzzy.reaching_singletons: 2 values, 5 expected',
                 'on_pressure must be below off_pressure',
                 'bench.brake[0].torque: 300.0 N m must lie in [0, 200]',
                 'bench.brake[0].stop: 0.5 s must be after start',
                 "bench.brake[1].torque: 'x' is not a number", 'extra: unknown section'):
        assert part in msg, (part, msg)


def test_file_checks_of_the_other_families(tmp_path):
    f = tmp_path / 'pid.yaml'
    f.write_text(yaml.safe_dump({'family': 'pid', 'machine': 'pressure_coupling_drive',
                                 'gains': {'kp': 0.0045, 'ki': True}, 'nominal_model': {}}))
    with pytest.raises(ValueError) as err:
        fam.load_config('pid', f)
    for part in ('gains.kd: missing', 'gains.ki: True is not a number',
                 'nominal_model: unknown section'):
        assert part in str(err.value)
    with pytest.raises(ValueError, match='file is for .smc., requested .pid.'):
        fam.load_config('pid', PARAMS_DIR / 'smc.yaml')
    with pytest.raises(ValueError, match='nominal_model.params_file: .* does not exist'):
        fam.load_config('smc', PARAMS_DIR / 'smc.yaml',
                        {'nominal_model': {'params_file': 'nope.yaml'}})
    with pytest.raises(ValueError, match='overlap'):
        fam.load_config('bench', PARAMS_DIR / 'bench.yaml',
                        {'bench': {'brake': [{'torque': 20, 'start': 0, 'stop': 10},
                                             {'torque': 50, 'start': 5, 'stop': 8}]}})
    with pytest.raises(ValueError, match='unknown controller family'):
        fam.load_config('lqr', PARAMS_DIR / 'smc.yaml')


def test_the_families_are_plug_ins_of_the_machine():
    from hydro_msgs_py import plugins
    if 'pressure_coupling_drive' not in plugins.machine_names():
        pytest.skip('the machine plug-in is not installed')
    from hydro_controllers.registry import make_controller
    for family in fam.FAMILIES:
        law = make_controller(family, machine='pressure_coupling_drive', control_period=TS,
                              overrides={'bench': {'brake': [{'torque': 20.0, 'start': 0.0}]}})
        assert law.family == family
        assert law.update(0.0, meas_at(), ref_at())[-1] == 20.0
    assert fam.IDENTIFICATION.family == 'identification'


# --- non-finite inputs -----------------------------------------------------------------------

@pytest.mark.parametrize('family', ['pid', 'smc', 'afsmc'])
def test_no_nan_out_of_nan_in(family):
    law = controller(family)
    law.update(0.0, meas_at(250.0), ref_at(300.0))
    for k, m in enumerate((meas_at(math.nan), meas_at(250.0, torque=math.nan),
                           meas_at(250.0, hp=math.nan), meas_at(math.inf))):
        out = law.update(0.002 * (k + 1), m, ref_at(300.0))
        assert all(math.isfinite(x) for x in out), (family, k, out)
    out = law.update(0.01, meas_at(250.0), Reference(0, [0.0], [math.nan], [0.0], [0.0]))
    assert out[0] == 0.0 and law.diagnostics()['measurement_ok'] == 0.0
    out = law.update(0.012, meas_at(250.0), ref_at(300.0))     # back to normal
    assert math.isfinite(out[0]) and law.diagnostics()['measurement_ok'] == 1.0
    assert law.diagnostics()['nonfinite'] >= 2.0


# --- AFSMC adaptation ------------------------------------------------------------------------

def test_afsmc_theta_moves_against_s_and_e_hat_grows_only_beyond_s0():
    law = controller('afsmc')
    law.use_channels(('dcm_voltage',))
    speed = law.speed
    e_hat0 = speed.e_hat
    theta0 = list(speed.theta)
    # a 2 rpm steady error (speed below the reference): s = c1 e = -7.5 rpm/s, |s| < s0 = 30
    for i in range(50):
        law.update(i * TS, meas_at(298.0, torque=5.0, stamp=i), ref_at(300.0, stamp=i))
    d = law.diagnostics()
    assert d['s'] == pytest.approx(-7.5, abs=1e-6)
    assert speed.e_hat == e_hat0 and d['adapting_E_hat'] == 0.0
    moved = np.array(speed.theta) - np.array(theta0)
    # theta' = -gamma1 s xi (D23): every consequent rises with its rule's firing strength
    xi = np.array(speed.basis(298.0, 5.0))
    assert np.all(moved >= 0.0) and moved.max() > 0.0
    assert np.argmax(moved) == np.argmax(xi)
    np.testing.assert_allclose(moved, 16.0 * 7.5 * RPM * TS * 50 * xi, rtol=1e-9)
    # a 20 rpm error: |s| >= c1 e = 75 rpm/s >= s0: E_hat grows by gamma2 |s| u_rfz dt (D24)
    law.update(0.1, meas_at(280.0), ref_at(300.0))
    d = law.diagnostics()
    assert d['adapting_E_hat'] == 1.0 and d['s'] <= -75.0
    grow = 0.2 * abs(d['s']) * RPM * d['u_rfz'] * TS
    assert d['u_rfz'] == 1.0 and speed.e_hat == pytest.approx(e_hat0 + grow, rel=1e-6)
    law.reset()
    assert speed.theta == theta0 and speed.e_hat == e_hat0


def test_afsmc_theta0_is_seeded_from_the_file():
    a = controller('afsmc').speed.theta0
    b = controller('afsmc').speed.theta0
    c = controller('afsmc', {'fuzzy': {'theta0': {'seed': 7}}}).speed.theta0
    assert a == b != c and len(a) == 25 and all(-1.0 <= x <= 1.0 for x in a)


def test_the_reaching_fuzzy_function_of_d21():
    alpha = [0.25, 0.6, 0.8, 0.92, 1.0]
    assert [laws.reaching_fuzzy(z, alpha) for z in (0.0, 0.25, 0.5, 0.75, 1.0, 3.0)] == \
        pytest.approx([0.25, 0.6, 0.8, 0.92, 1.0, 1.0])
    assert laws.reaching_fuzzy(0.125, alpha) == pytest.approx(0.425)
    basis = laws.FuzzyBasis([[0, 250, 500, 750, 1000], [-150, -75, 0, 75, 150]], [250, 75])
    xi = basis(300.0, 10.0)
    assert sum(xi) == pytest.approx(1.0) and len(xi) == 25
    assert sum(basis(1e6, -1e6)) == pytest.approx(1.0)      # far outside: nearest rule


def test_each_law_names_the_paper_and_its_equations():
    for obj in (laws.SpeedPid, laws.SpeedSmc, laws.SpeedAfsmc, bench_mod):
        doc = inspect.getdoc(obj) or ''
        assert 'Ahn et al. 2011' in doc or 'Ahn, Ho & Do' in doc, obj
    assert '(D15)' in inspect.getdoc(laws.SpeedSmc)
    for eq in ('(D20)', '(D22)', '(D23)', '(D24)'):
        assert eq in inspect.getdoc(laws.SpeedAfsmc)
