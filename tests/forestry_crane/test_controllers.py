"""Control laws against hand-worked values, the estimator, the model terms and the registry."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from hydro_msgs_py.domain import Measurement, Reference
from hydro_plants.forestry_crane import ForestryCrane, load_crane_params
from hydro_plants.forestry_crane.model import acceleration, control_terms
from hydro_plants.paramfile import packaged_params
from hydro_plants.forestry_crane.sensors import CraneSensors
from hydro_controllers.base import Controller, PeriodClock, sat, sgn
from hydro_controllers.forestry_crane.estimators import BoomStateEstimator, KinematicKalmanFilter
from hydro_controllers.pid import PidController, PidGains
from hydro_controllers.registry import (families, load_controller_config, make_controller,
                                        packaged_params_file)

from hydro_controllers.forestry_crane.smc import (FirstOrderSmc, NominalCraneModel, SmcLimits,
                                   StateDependentFirstOrderSmc,
                                   StateDependentSuperTwistingSmc, SuperTwistingSmc)

FAMILIES = families('forestry_crane')


# --- fakes: a model with fixed f, gu and an estimator returning fixed estimates ----------------

class FakeModel:
    def __init__(self, f: float = 1.0, gp: float = 20.0, gm: float = 10.0) -> None:
        self.f, self.gp, self.gm = f, gp, gm

    def terms(self, q, qd, qdd, pa, pb):
        return self.f, self.gp, self.gm


LIM = SmcLimits(gu_min=1.0)


class FakeEstimator:
    position = velocity = acceleration = bias = 0.0

    def __init__(self, q: float, v: float, a: float) -> None:
        self.values = (q, v, a)

    def reset(self) -> None:
        pass

    def update(self, encoder, pa, pb, dt=None):
        self.position, self.velocity, self.acceleration = self.values
        return self.values


MEAS = Measurement(stamp_ns=0, position=[0.0], pressures={'chamber_a': 2e6, 'chamber_b': 0.0})
# e = 0.1, e' = 0.1, e'' = 0.2 with the fake estimate (0.1, 0.2, 0.3)
REF = Reference(stamp_ns=0, position=[0.0], velocity=[0.1], acceleration=[0.1], jerk=[0.5])


def test_helpers():
    assert sat(3.0) == 1.0 and sat(-3.0) == -1.0 and sat(0.25) == 0.25
    assert sgn(0.0) == 0.0 and sgn(-2.0) == -1.0
    clock = PeriodClock(1e-3)
    assert clock.step(5.0) == 1e-3 and clock.step(5.002) == pytest.approx(2e-3)
    assert clock.step(5.002) == 1e-3          # repeated stamp -> period
    assert clock.step(9.0) == 1e-3            # jump -> period


def test_smc1_hand_worked():
    c = FirstOrderSmc(lam=2.0, k=3.0, phi=0.5, model=FakeModel(), estimator=FakeEstimator(
        0.1, 0.2, 0.3), limits=LIM)
    u = c.update(0.0, MEAS, REF)
    # s = e'' + 2 lam e' + lam^2 e = 0.2 + 0.4 + 0.4 = 1.0; sat(1/0.5) = 1 -> u_s = 3
    assert c.s == pytest.approx(1.0)
    assert c.switching == pytest.approx(3.0)
    # w = q_d''' - f - 2 lam e'' - lam^2 e' - k = 0.5 - 1 - 0.8 - 0.4 - 3 = -4.7 < 0 -> gu- = 10
    assert u == [pytest.approx(-0.47)]
    assert c.gu == 10.0
    # inside the boundary layer the switching term is linear: phi = 2 -> k s / phi = 1.5
    c2 = FirstOrderSmc(2.0, 3.0, 2.0, FakeModel(), FakeEstimator(0.1, 0.2, 0.3), LIM)
    c2.update(0.0, MEAS, REF)
    assert c2.switching == pytest.approx(1.5)


def test_smc1_sd_hand_worked():
    c = StateDependentFirstOrderSmc(lam=2.0, k=5.0, delta=0.1, phi=0.01, model=FakeModel(),
                                    estimator=FakeEstimator(0.1, 0.2, 0.3), limits=LIM)
    u = c.update(0.0, MEAS, REF)
    # (k |s| + delta) sgn s = 5.1; w = 0.5 - 1 - 0.8 - 0.4 - 5.1 = -6.8 -> /gu- = -0.68
    assert c.switching == pytest.approx(5.1)
    assert u == [pytest.approx(-0.68)]


def test_positive_demand_uses_gu_plus():
    c = FirstOrderSmc(2.0, 3.0, 0.5, FakeModel(f=-10.0), FakeEstimator(0.1, 0.2, 0.3), LIM)
    # w = 0.5 + 10 - 0.8 - 0.4 - 3 = 6.3 >= 0 -> gu+ = 20
    assert c.update(0.0, MEAS, REF) == [pytest.approx(6.3 / 20.0)]


def test_smc2_hand_worked_two_steps():
    c = SuperTwistingSmc(1.0, 2.0, 3.0, alpha=2.0, beta=4.0, model=FakeModel(),
                         estimator=FakeEstimator(0.1, 0.2, 0.3), limits=LIM, control_period=1e-3)
    assert (c.c2, c.c1, c.c0) == (6.0, 11.0, 6.0)
    u = c.update(0.0, MEAS, REF)
    # s = e'' + c2 e' + c1 e + c0 Int e = 0.2 + 0.6 + 1.1 + 0 = 1.9
    assert c.s == pytest.approx(1.9)
    us = 2.0 * math.sqrt(1.9)
    w = 0.5 - 1.0 - 6 * 0.2 - 11 * 0.1 - 6 * 0.1 - us
    assert u == [pytest.approx(w / 10.0)]
    # after the step: Int e = e dt, twisting integral = beta sgn(s) dt
    assert c.int_e == pytest.approx(1e-4) and c.twist == pytest.approx(4e-3)
    u2 = c.update(1e-3, MEAS, REF)
    s2 = 1.9 + 6 * 1e-4
    assert c.s == pytest.approx(s2)
    w2 = 0.5 - 1.0 - 1.2 - 1.1 - 0.6 - (2.0 * math.sqrt(s2) + 4e-3)
    assert u2 == [pytest.approx(w2 / 10.0)]


def test_smc2_sd_gains_grow_with_s():
    c = StateDependentSuperTwistingSmc(1.0, 2.0, 3.0, alpha0=2.0, alpha1=1.0, beta0=4.0,
                                       beta1=2.0, model=FakeModel(),
                                       estimator=FakeEstimator(0.1, 0.2, 0.3))
    assert c.gains(0.0) == (2.0, 4.0)
    assert c.gains(-1.5) == (3.5, 7.0)
    c.update(0.0, MEAS, REF)
    assert c.switching == pytest.approx((2.0 + 1.9) * math.sqrt(1.9))
    assert c.twist == pytest.approx((4.0 + 2 * 1.9) * 1e-3)


def test_gu_guard_clip_and_anti_windup():
    lim = SmcLimits(gu_min=50.0)
    c = SuperTwistingSmc(1.0, 2.0, 3.0, 2.0, 4.0, FakeModel(f=-1e3, gp=0.0, gm=-5.0),
                         FakeEstimator(-0.1, 0.0, 0.0), limits=lim)
    ref = Reference(0, [0.0], [0.0], [0.0], [0.0])
    for k in range(5):
        u = c.update(k * 1e-3, MEAS, ref)
        # gu+ = 0 is floored at gu_min: u_raw = w / 50, far above 1 -> clipped, finite
        assert u == [1.0] and math.isfinite(c.u_raw) and c.gu == 50.0
    # e < 0 while saturated high: Int e must not wind further down; s < 0: twist not down
    assert c.int_e == 0.0 and c.twist == 0.0


def test_pid_hand_worked_and_anti_windup():
    g = PidGains(kp=2.0, ki=1.0, kd=0.01, derivative_filter=0.01, integral_limit=1.0)
    c = PidController(g, control_period=1e-3)
    meas = Measurement(0, position=[0.0])
    u1 = c.update(0.0, meas, Reference(0, [0.1], [0], [0], [0]))
    assert u1 == [pytest.approx(0.2)]
    u2 = c.update(1e-3, meas, Reference(0, [0.2], [0], [0], [0]))
    d = 0.01 * 0.1 / (0.01 + 1e-3)
    assert u2 == [pytest.approx(0.4 + 1.0 * 0.1e-3 + d)]
    # saturated: the integrator holds
    c.reset()
    for k in range(100):
        c.update(k * 1e-3, meas, Reference(0, [1.0], [0], [0], [0]))
    assert c.u == 1.0 and c.integral == 0.0
    # error reversing while saturated is integrated
    c.update(0.1, meas, Reference(0, [-0.01], [0], [0], [0]))
    assert c.integral < 0.0


def test_kalman_filter_tracks_known_motion():
    """Kinematic KF: quantised position of a known sinusoidal motion, exact acceleration input
    plus a constant unknown acceleration offset that the bias state must absorb."""
    res = 2 * math.pi / 4000
    kf = KinematicKalmanFilter(1e-3, res / math.sqrt(12), 0.05, 1.0, 0.02, 0.5)
    w = 2 * math.pi * 0.5
    errs = []
    for k in range(4000):
        t = k * 1e-3
        q = 0.2 * math.sin(w * t) + 0.05 * t * t  # + 0.1 rad/s^2 unmodelled
        y = math.floor(q / res) * res + res / 2
        if k == 0:
            kf.initialise(y)
        else:
            kf.predict(-0.2 * w * w * math.sin(w * (t - 1e-3)), 1e-3)
            kf.correct(y)
        errs.append(kf.v - (0.2 * w * math.cos(w * t) + 0.1 * t))
    errs = np.array(errs[1000:])
    assert np.sqrt(np.mean(errs ** 2)) < 0.01        # rad/s; one count per ms is 1.57 rad/s
    assert kf.d == pytest.approx(0.1, abs=0.05)


@pytest.mark.parametrize('preset', ['nominal', 'perturbed'])
def test_boom_estimator_on_simulated_run(preset):
    """Model-based KF (nominal model) on a simulated open-loop run of the (perturbed) crane:
    the velocity error is small, far below what a backward difference of the encoder gives."""
    nominal = NominalCraneModel(load_crane_params(), friction_smoothing_speed=0.02)
    est = BoomStateEstimator(nominal.acceleration, 1e-3, nominal.resolution, 0.3, 1.0)
    plant_params = load_crane_params(preset=preset)
    plant = ForestryCrane(plant_params)
    plant.reset(0.2)
    sensors = CraneSensors.from_params(plant_params, seed=3)
    ev, ebd = [], []
    q_prev = None
    for k in range(4000):
        t = k * 1e-3
        x = plant.states[0]
        q, pr = sensors.measure(x, 20e6)
        _, v, _ = est.update(q, pr['chamber_a'], pr['chamber_b'])
        if k > 500:
            ev.append(v - x[1])
            ebd.append((q - q_prev) / 1e-3 - x[1])
        q_prev = q
        plant.step(0.4 * math.sin(2 * math.pi * 0.4 * t) + 0.1 * math.sin(2 * math.pi * 2.3 * t))
    rms = float(np.sqrt(np.mean(np.square(ev))))
    assert rms < (0.02 if preset == 'nominal' else 0.03)     # rad/s
    assert rms < 0.1 * float(np.sqrt(np.mean(np.square(ebd))))


def test_nominal_model_terms_match_control_terms():
    params = load_crane_params()
    m = NominalCraneModel(params, friction_smoothing_speed=None, quasi_steady_chamber_b=False)
    p = params.vector()
    q, v, a, pa, pb = 0.3, 0.2, 0.5, 3.0e6, 2.0e4
    f, gp, gm = m.terms(q, v, a, pa, pb)
    f_ref, gp_ref = control_terms(p, q, v, a, pa, pb, 1.0)
    _, gm_ref = control_terms(p, q, v, a, pa, pb, -1.0)
    assert (f, gp, gm) == pytest.approx((f_ref, gp_ref, gm_ref))
    # gu- / gu+ = K- sqrt(pA - pT) / (K+ sqrt(pS - pA)) (A15)
    kp, km = params.flow_gain_extend, params.flow_gain_retract
    assert gm / gp == pytest.approx(km * math.sqrt(pa) / (kp * math.sqrt(20e6 - pa)), rel=1e-3)
    assert m.acceleration(q, v, pa, pb) == pytest.approx(acceleration(p, q, v, pa, pb))


def test_quasi_steady_chamber_b_has_zero_derivative():
    params = load_crane_params()
    m = NominalCraneModel(params)
    q, v, pa = 0.2, -0.15, 2.5e6
    pb = m.chamber_b_quasi_steady(q, v, pa)
    # (A12) with this pB: AB J q' + Cil (pA - pB) - (pB - pT)/RB = 0
    from hydro_plants.forestry_crane import kernels as k
    _, jac, _ = k.geometry(q, params.vector())
    flow = (params.annulus_area * jac * v + params.internal_leakage * (pa - pb)
            - (pb - params.tank_pressure) / params.chamber_b_resistance)
    assert abs(flow) < 1e-12
    # the noisy measured pB does not enter f any more
    f1 = m.terms(q, v, 0.0, pa, pb + 2e4)[0]
    f2 = m.terms(q, v, 0.0, pa, pb - 2e4)[0]
    assert f1 == f2


# --- registry ------------------------------------------------------------------------------

def test_every_family_builds_from_its_packaged_file():
    assert FAMILIES == ('pid', 'smc1', 'smc1_sd', 'smc2', 'smc2_sd')
    for fam in FAMILIES:
        assert packaged_params_file(fam, machine='forestry_crane').is_file()
        c = make_controller(fam, machine='forestry_crane')
        assert isinstance(c, Controller) and c.family == fam
        c.reset()
        u = c.update(0.0, Measurement(0, [0.0], pressures={'chamber_a': 2.6e6,
                                                           'chamber_b': 0.0}),
                     Reference(0, [0.0], [0.0], [0.0], [0.0]))
        assert len(u) == 1 and -1.0 <= u[0] <= 1.0
        if fam != 'pid':
            assert isinstance(c.diagnostics()['s'], float)


def test_overrides_and_nominal_file(tmp_path: Path):
    c = make_controller('smc1', overrides={'gains': {'k': 7.0}}, machine='forestry_crane')
    assert c.k == 7.0 and c.lam == 18.0
    # a controller file naming its own nominal plant file (relative path) and preset
    plant_file = tmp_path / 'my_crane.yaml'
    plant_file.write_text(packaged_params('forestry_crane').read_text())
    cfg = yaml.safe_load(packaged_params_file('smc1_sd', machine='forestry_crane').read_text())
    cfg['nominal_model']['params_file'] = 'my_crane.yaml'
    cfg['nominal_model']['preset'] = 'perturbed'
    (tmp_path / 'ctrl.yaml').write_text(yaml.safe_dump(cfg))
    c = make_controller('smc1_sd', tmp_path / 'ctrl.yaml', machine='forestry_crane')
    assert c.model.params.configuration.payload == 130.0


def test_unknown_family_lists_known():
    with pytest.raises(ValueError) as exc:
        make_controller('lqr', machine='forestry_crane')
    for fam in FAMILIES:
        assert fam in str(exc.value)
    with pytest.raises(ValueError, match='unknown machine .excavator.; installed'):
        make_controller('pid', machine='excavator')


def test_bad_files_list_every_problem(tmp_path: Path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump({
        'family': 'smc1', 'gains': {'lam': 'fast', 'k': -1.0, 'gamma': 2.0},
        'estimator': {'bias_noise': 1.0, 'colour': 'red'}, 'extra': 1}))
    with pytest.raises(ValueError) as exc:
        make_controller('smc1', bad, machine='forestry_crane')
    msg = str(exc.value)
    for part in ['gains.lam', 'not a number', 'gains.k', 'must be >= 0', 'gains.phi: missing',
                 'gains.gamma: unknown', 'estimator.colour', 'extra: unknown section']:
        assert part in msg, part
    with pytest.raises(ValueError, match='requested'):
        make_controller('smc2', packaged_params_file('smc1', machine='forestry_crane'),
                        machine='forestry_crane')
    with pytest.raises(ValueError, match='does not exist'):
        make_controller('pid', tmp_path / 'missing.yaml', machine='forestry_crane')
    (tmp_path / 'notyaml.yaml').write_text('gains: [1, 2\n')
    with pytest.raises(ValueError, match='not valid YAML'):
        make_controller('pid', tmp_path / 'notyaml.yaml', machine='forestry_crane')
    cfg = yaml.safe_load(packaged_params_file('smc2', machine='forestry_crane').read_text())
    cfg['nominal_model']['params_file'] = 'nowhere.yaml'
    (tmp_path / 'nominal.yaml').write_text(yaml.safe_dump(cfg))
    with pytest.raises(ValueError, match='nominal_model.params_file'):
        make_controller('smc2', tmp_path / 'nominal.yaml', machine='forestry_crane')


def test_config_reports_source_and_defaults():
    cfg = load_controller_config('smc2_sd', machine='forestry_crane')
    assert cfg['source'].endswith('forestry_crane/params/smc2_sd.yaml')
    assert cfg['nominal_model']['params_file'] is None
    assert cfg['limits']['gu_min'] > 0


def test_missing_pressures_give_a_clear_error():
    c = make_controller('smc1', machine='forestry_crane')
    with pytest.raises(ValueError, match='chamber_a and chamber_b'):
        c.update(0.0, Measurement(0, [0.0]), Reference(0, [0.0], [0.0], [0.0], [0.0]))
