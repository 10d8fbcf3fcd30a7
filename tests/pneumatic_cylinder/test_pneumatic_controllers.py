"""SMCL and SMCN of seed 001 against hand-worked values; the valve table; registry; references;
closed-loop sanity on the paper's nominal case."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydro_msgs_py.domain import Measurement, Reference
from hydro_controllers.pneumatic_cylinder.smc import (BackwardDifference, LinearModelSmc,
                                             NominalPneumaticModel, NonlinearModelSmc)
from hydro_controllers.registry import families, load_controller_config, make_controller
from hydro_controllers.trajectories import (default_spec, default_trajectory, make_trajectory,
                                            paper_sine_spec)
from hydro_plants.pneumatic_cylinder import load_pneumatic_params

H = 2e-3
M = 'pneumatic_cylinder'


def feed(ctrl, ys, ref, pressures=None):
    """Feed encoder samples ys at 500 Hz; return the last command."""
    u = None
    for i, y in enumerate(ys):
        u = ctrl.update(i * H, Measurement(stamp_ns=int(i * H * 1e9), position=[y],
                                           pressures=pressures or {}), ref)
    return u[0]


def test_backward_differences():
    d = BackwardDifference(H)
    assert d.update(0.0, 0.0) == (0.0, 0.0)
    assert d.update(H, 1e-5) == pytest.approx((0.005, 2.5))
    assert d.update(2 * H, 3e-5) == pytest.approx((0.01, 2.5))
    assert d.update(4 * H, 3e-5) == pytest.approx((0.0, -2.5))   # a missed period: dt = 2h
    d.reset()
    assert d.update(0.0, 1.0) == (0.0, 0.0)


def test_smcl_hand_worked():
    """(9)-(12): y = 3e-5 m, y' = 0.01 m/s, y'' = 2.5 m/s^2 by backward differences; reference
    2e-5 m, 0.01 m/s, 2 m/s^2, 1 m/s^3. S = 0.5 + 0 + 4900 * 1e-5 = 0.549;
    u_eq = (1 + 17.27 * 2.5 + 405.8 * 0.01 - 140 * 0.5 - 0) / 926.8; u_s = -0.7 * 0.549 / 4."""
    ctrl = make_controller('smcl', machine=M, control_period=H)
    assert isinstance(ctrl, LinearModelSmc)
    assert (ctrl.n0, ctrl.d1, ctrl.d2) == (926.8, 405.8, 17.27)
    assert (ctrl.gains.lam, ctrl.gains.ks, ctrl.gains.phi) == (70.0, 0.7, 4.0)
    ref = Reference(0, [2e-5], [0.01], [2.0], [1.0])
    u = feed(ctrl, [0.0, 1e-5, 3e-5], ref)
    expected = (1.0 + 17.27 * 2.5 + 405.8 * 0.01 - 140.0 * 0.5) / 926.8 - 0.7 * 0.549 / 4.0
    assert u == pytest.approx(expected, rel=1e-9)
    d = ctrl.diagnostics()
    assert d['s'] == pytest.approx(0.549) and d['u_s'] == pytest.approx(-0.7 * 0.549 / 4)
    # far off the surface: full switching, and the command is clipped to the valve's range
    assert feed(ctrl, [0.0, 0.0, 0.0], Reference(0, [0.01], [0.5], [0.0], [0.0])) == 2.5


def test_smcn_hand_worked():
    """(20), (22): H = k pa A y' / (ya0 + y) + k pb A y' / (yb0 - y);
    U_hat = H + Cvf y'' + M (y_d''' - 2 lam (y'' - y_d'') - lam^2 (y' - y_d')); u_eq solves
    U(u_eq) = U_hat in the table; u = u_eq - ks sat(S / phi)."""
    ctrl = make_controller('smcn', machine=M, control_period=H)
    assert isinstance(ctrl, NonlinearModelSmc)
    m = ctrl.model
    assert m.mass == pytest.approx(6.5) and m.viscous == 78.0
    pa, pb = 6.0e5, 5.2e5
    ref = Reference(0, [2e-5], [0.01], [2.0], [1.0])
    u = feed(ctrl, [0.0, 1e-5, 3e-5], ref, {'chamber_a': pa, 'chamber_b': pb})
    a = math.pi * 0.025 ** 2 / 4
    y, v, acc = 3e-5, 0.01, 2.5
    h_term = 1.4 * pa * a * v / (0.32 + y) + 1.4 * pb * a * v / (0.32 - y)
    u_hat = h_term + 78.0 * acc + 6.5 * (1.0 - 140.0 * 0.5 - 4900.0 * 0.0)
    assert ctrl.diagnostics()['u_hat'] == pytest.approx(u_hat, rel=1e-9)
    u_s = -0.7 * 0.549 / 4.0
    assert m.u_term(u - u_s, y, pa, pb) == pytest.approx(u_hat, rel=1e-6, abs=1e-6)


def test_valve_table_inversion_round_trip_and_clamp():
    model = NominalPneumaticModel(load_pneumatic_params())
    rng = np.random.default_rng(0)
    for _ in range(50):
        pa, pb, y = rng.uniform(1.5e5, 7e5), rng.uniform(1.5e5, 7e5), rng.uniform(-0.25, 0.25)
        lo, hi = model.u_term(-2.5, y, pa, pb), model.u_term(2.5, y, pa, pb)
        target = rng.uniform(lo, hi)
        u = model.solve(target, y, pa, pb)
        assert -2.5 <= u <= 2.5
        assert model.u_term(u, y, pa, pb) == pytest.approx(target, rel=1e-6, abs=1e-3)
    assert model.solve(1e9, 0.0, 5e5, 5e5) == 2.5
    assert model.solve(-1e9, 0.0, 5e5, 5e5) == -2.5
    # at the null pressures, zero force rate needs a centred valve
    p0 = load_pneumatic_params().valve().null_pressure()
    assert model.solve(0.0, 0.0, p0, p0) == pytest.approx(0.0, abs=2e-3)


def test_registry_keeps_the_crane_and_adds_the_pneumatic_families(tmp_path):
    assert families('forestry_crane') == ('pid', 'smc1', 'smc1_sd', 'smc2', 'smc2_sd')
    assert families(M) == ('smcl', 'smcn')
    with pytest.raises(ValueError, match='known families for pneumatic_cylinder: smcl, smcn'):
        make_controller('smc1', machine=M)
    with pytest.raises(ValueError, match='known families for forestry_crane'):
        make_controller('smcl', machine='forestry_crane')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('family: smcl\nmachine: pneumatic_cylinder\nlinear_model: {n0: -1, d1: 1}\n'
                   'gains: {lam: 70, ks: x, phi: 4, extra: 1}\nbogus: 1\n')
    with pytest.raises(ValueError) as exc:
        load_controller_config('smcl', bad, machine=M)
    msg = str(exc.value)
    for part in ('linear_model.n0', 'linear_model.d2: missing', 'gains.ks', 'gains.extra',
                 'bogus: unknown section'):
        assert part in msg, part
    cfg = load_controller_config('smcn', machine=M, overrides={'gains': {'ks': 0.5}})
    assert cfg['gains'] == {'lam': 70.0, 'ks': 0.5, 'phi': 4.0}
    assert cfg['nominal_model']['preset'] == 'horizontal_5.8kg'


def test_paper_references():
    traj = default_trajectory(M)
    assert traj.start == -0.1
    disp = [2 * math.pi * A / w ** 2 for _, _, _, A, w in traj.segments]
    assert disp == pytest.approx([0.100, 0.150, -0.250, 0.003], abs=1.5e-3)   # paper rounds
    omegas = [w for *_, w in traj.segments]
    assert omegas == pytest.approx([6.3, 6.3, 6.3, 20.9])
    assert [A for *_, A, _ in traj.segments] == pytest.approx([0.63, 0.94, -1.58, 0.21])
    starts = [s[0] for s in traj.segments]
    ends = [s[1] for s in traj.segments]
    assert np.diff(starts) - (np.array(ends[:-1]) - starts[:-1]) == pytest.approx([2.0] * 3)
    assert default_spec(M)['segments'][0] == {'acceleration': 0.63, 'omega': 6.3,
                                               'dwell_after': 2.0}
    with pytest.raises(ValueError, match='omega must be > 0'):
        make_trajectory({'type': 'cycloidal', 'start': 0,
                         'segments': [{'acceleration': 1, 'omega': 0}]})
    sine = make_trajectory(paper_sine_spec(0.5))
    assert sine.sample(0.0)[:2] == (0.0, 0.0)
    assert sine.sample(2.5)[0] == pytest.approx(0.070)     # full amplitude after the ramp
    assert sine.duration == pytest.approx(6.0)


@pytest.mark.parametrize('family,bound', [('smcl', 0.5), ('smcn', 0.4)])
def test_nominal_sine_is_tracked_to_a_fraction_of_a_millimetre(family, bound):
    """Abstract: 0.5 Hz, 70 mm sine, 5.8 kg, horizontal: SMCN < 0.4 mm RMSE."""
    from hydro_scenarios.pneumatic_cylinder.experiment import Case, run_case_inprocess
    r = run_case_inprocess(Case('I', 'sine_0.5Hz', family), seed=0)
    assert r['rmse_mm'] < bound
    run = r['run']
    assert np.all(np.abs(run['command']) <= 2.5)
    assert np.ptp(run['position']) > 0.13                  # it did move +-70 mm


def test_smcn_table_is_built_from_a_fitted_valve():
    """SMCN's table comes from the valve constants a flow identification fits (the paper's
    table came from functions fitted to experiments): exact data give the valve back; the
    packaged file's 3 % calibration error and 2 % scatter leave errors of their size."""
    from hydro_plants.pneumatic_cylinder.valve import FlowIdentification
    valve = load_pneumatic_params().valve()
    exact = FlowIdentification().fit(valve)
    assert exact.max_conductance == pytest.approx(valve.max_conductance, rel=1e-6)
    assert exact.underlap == pytest.approx(valve.underlap, rel=1e-4)
    ctrl = make_controller('smcn', machine=M, control_period=H)
    fitted = ctrl.model.valve
    assert fitted != valve
    assert fitted.max_conductance == pytest.approx(1.03 * valve.max_conductance, rel=0.01)
    assert fitted.underlap == pytest.approx(valve.underlap, rel=0.1)
    assert fitted.critical_ratio == pytest.approx(valve.critical_ratio, abs=0.03)
    assert ctrl.model.table.fa[-1, 0] == pytest.approx(
        fitted.fa(2.5, ctrl.model.table.pressures[0]))
    # the identification section is validated with the rest of the file; null = exact table
    with pytest.raises(ValueError) as exc:
        load_controller_config('smcn', machine=M, overrides={'table': {'identification': {
            'flow_noise_std': -0.1, 'bogus': 1}}})
    assert 'table.identification.flow_noise_std' in str(exc.value)
    assert 'table.identification.bogus: unknown' in str(exc.value)
    exact = load_controller_config('smcn', machine=M,
                                   overrides={'table': {'identification': None}})
    assert exact['identification'] is None
