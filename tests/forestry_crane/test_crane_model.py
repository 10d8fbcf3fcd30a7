"""Physics sanity of the forestry crane model (docs/models/forestry_crane.md)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydro_plants.forestry_crane import ForestryCrane, load_crane_params
from hydro_plants.paramfile import ParameterError


@pytest.fixture(scope='module')
def params():
    return load_crane_params()


def no_leak(p):
    return p.replace(internal_leakage=0.0, external_leakage=0.0)


def test_rigid_body_constants_match_models_md(params):
    th1, th2, th3, th4 = params.theta
    assert th1 == pytest.approx(6.8e3, rel=0.01)
    assert th2 == pytest.approx(1.64e3, rel=0.01)
    assert th3 == pytest.approx(0.99e3, rel=0.01)
    assert th4 == pytest.approx(2.77e3, rel=0.01)


def test_stroke_spans_the_joint_range(params):
    assert params.q_min == pytest.approx(-0.4)
    assert params.q_max == pytest.approx(1.2, abs=0.02)


def test_equilibrium_holds_a_load_without_leakage(params):
    for preset in ('nominal', 'perturbed'):
        m = ForestryCrane(no_leak(params.with_preset(preset)))
        x0 = m.equilibrium(0.4)
        out = m.simulate(np.zeros(5000), x0=x0)
        assert np.all(np.abs(out[0, :, 0] - 0.4) < 1e-5), preset
        assert np.all(np.abs(out[0, :, 1]) < 1e-4), preset


def test_leakage_makes_the_loaded_boom_creep_down(params):
    m = ForestryCrane(params)
    out = m.simulate(np.zeros(5000), x0=m.equilibrium(0.4))
    assert out[0, -1, 0] < 0.4 - 1e-6          # sinks: oil leaks out of chamber A
    assert out[0, -1, 0] > 0.4 - 0.01          # but slowly


def test_zero_flow_gives_no_motion_from_rest(params):
    m = ForestryCrane(no_leak(params))
    x0 = m.equilibrium(0.2)
    out = m.simulate(np.zeros(2000), x0=x0)
    assert np.max(np.abs(out[0, :, 1])) < 1e-4


def test_sign_conventions(params):
    m = ForestryCrane(params)
    up = m.simulate(np.full(500, 0.5), x0=m.equilibrium(0.3))
    down = m.simulate(np.full(500, -0.5), x0=m.equilibrium(0.3))
    assert up[0, -1, 0] > 0.3 + 0.01 and up[0, -1, 1] > 0      # u > 0 extends: boom lifts
    assert down[0, -1, 0] < 0.3 - 0.01 and down[0, -1, 1] < 0  # u < 0 retracts: boom lowers
    push = m.simulate(np.zeros(200), x0=m.equilibrium(0.3), tau_ext=np.full(200, 2000.0))
    assert push[0, -1, 0] > 0.3                                # + torque acts along + q
    # lowering with gravity assist is slower than lifting with these valve gains
    # (docs/models/forestry_crane.md, section A3)
    assert (up[0, -1, 0] - 0.3) > (0.3 - down[0, -1, 0])


def test_pressures_stay_between_vapour_floor_and_relief(params):
    rng = np.random.default_rng(1)
    m = ForestryCrane(params)
    u = np.repeat(rng.uniform(-1, 1, 100), 100)           # 10 s of random valve steps
    out = m.simulate(u, x0=m.equilibrium(0.4))
    pa, pb = out[0, :, 2], out[0, :, 3]
    assert np.all(np.isfinite(out))
    assert pa.min() >= params.vapour_floor - 1.0
    assert pb.min() >= params.vapour_floor - 1.0
    assert pa.max() <= params.relief_pressure * 1.05
    assert pb.max() <= params.supply_pressure


def test_end_stops_hold_and_never_nan(params):
    m = ForestryCrane(params)
    top = m.simulate(np.ones(8000), x0=m.equilibrium(0.4))
    bottom = m.simulate(-np.ones(15000), x0=m.equilibrium(0.4))
    x_top = m.outputs(top)['stroke'][0]
    x_bottom = m.outputs(bottom)['stroke'][0]
    assert np.all(np.isfinite(top)) and np.all(np.isfinite(bottom))
    assert x_top.max() <= params.stroke + 1e-3          # at most 1 mm into the stop
    assert x_top[-1] == pytest.approx(params.stroke, abs=1e-3)
    assert x_bottom.min() >= -1e-3
    assert x_bottom[-1] == pytest.approx(0.0, abs=1e-3)
    assert abs(top[0, -1, 1]) < 1e-3 and abs(bottom[0, -1, 1]) < 1e-3


def test_hydraulic_natural_frequency_is_boom_class(params):
    """docs/models/forestry_crane.md (A3): about 6 Hz. Kick the boom with the valve closed,
    count oscillations."""
    m = ForestryCrane(no_leak(params).replace(coulomb=0.0, coulomb_asymmetry=0.0,
                                                viscous=200.0, viscous_asymmetry=0.0))
    tau = np.zeros(2000)
    tau[:5] = 2e4
    out = m.simulate(np.zeros(2000), x0=m.equilibrium(0.4), tau_ext=tau)
    v = out[0, 10:, 1]
    crossings = np.sum(np.diff(np.sign(v)) != 0)
    freq = crossings / 2 / (len(v) * 1e-3)
    assert 4.0 < freq < 8.0


def test_batch_equals_individual_runs(params):
    sets = [params, params.with_preset('perturbed'), params.replace(bulk_modulus=0.8e9)]
    rng = np.random.default_rng(2)
    u = np.repeat(rng.uniform(-0.6, 0.6, 20), 100)
    batch = ForestryCrane(sets).simulate(u)
    for i, p in enumerate(sets):
        single = ForestryCrane(p).simulate(u)
        np.testing.assert_allclose(batch[i], single[0], rtol=1e-12, atol=1e-9)


def _closed_loop(params, substeps):
    """10 s of a PD loop on the true state (independent of the controller package)."""
    m = ForestryCrane(params, substeps=substeps)
    m.reset(0.0)
    qs = []
    for k in range(10000):
        t = k * 1e-3
        ref = 0.3 * (1 - math.cos(2 * math.pi * 0.2 * t))
        q, qd = m.states[0, 0], m.states[0, 1]
        m.step(4.0 * (ref - q) - 0.3 * qd)
        qs.append(m.states[0, 0])
    return np.array(qs)


def test_halving_the_step_changes_a_closed_loop_run_by_under_0p1_percent(params):
    a = _closed_loop(params, params.substeps)
    b = _closed_loop(params, 2 * params.substeps)
    assert np.ptp(a) > 0.3
    assert np.max(np.abs(a - b)) < 1e-3 * np.ptp(a)


def test_parameter_file_errors_name_the_problem(tmp_path):
    with pytest.raises(ParameterError, match='does not exist'):
        load_crane_params(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('model: forestry_crane\nhydraulics: {bulk_modulus: -3, supply_pressure: abc}\n')
    with pytest.raises(ParameterError) as err:
        load_crane_params(bad)
    assert 'hydraulics.bulk_modulus' in str(err.value)
    assert 'hydraulics.supply_pressure' in str(err.value)
    bad.write_text('[1, 2')
    with pytest.raises(ParameterError, match='not valid YAML'):
        load_crane_params(bad)
    bad.write_text('model: pneumatic_cylinder\n')
    with pytest.raises(ParameterError, match='expected'):
        load_crane_params(bad)


def test_parameter_file_round_trip(tmp_path, params):
    import yaml
    f = tmp_path / 'p.yaml'
    f.write_text(yaml.safe_dump(params.to_dict()))
    again = load_crane_params(f)
    np.testing.assert_allclose(again.vector(), params.vector())
    assert again.with_preset('perturbed').theta == params.with_preset('perturbed').theta
