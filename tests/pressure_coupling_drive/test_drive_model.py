"""Physics of the hydraulic pressure-coupling drive (Ahn, Ho & Do 2011, seed 003;
docs/models/pressure_coupling_drive.md): parameters, the laws against hand-worked values,
steady states, the DCM's dead-zone and limit, the pump hysteresis and the relief valve, the
accumulator's energy balance, the integrator's convergence, batches and input checks."""
from __future__ import annotations

import ast
import inspect
import math

import numpy as np
import pytest
import yaml

from hydro_plants.paramfile import ParameterError
from hydro_plants.pressure_coupling_drive import kernels as k
from hydro_plants.pressure_coupling_drive.model import (PUMP_AUTO, PressureCouplingDrive,
                                                        gas_energy_change)
from hydro_plants.pressure_coupling_drive.params import (INDEX, RPM, SPEC, DriveParams,
                                                         load_drive_params)
from hydro_plants.pressure_coupling_drive.sensors import DriveSensors

BAR = 1e5
DMAX = 55e-6 / (2 * math.pi)


@pytest.fixture(scope='module')
def params() -> DriveParams:
    return load_drive_params()


def constant_pressure(params: DriveParams) -> DriveParams:
    """An accumulator so large that ps does not move during a test (1e6 m^3 of gas)."""
    return params.replace(gas_volume=1.0e6)


# --- parameters -------------------------------------------------------------------------

def test_packaged_parameters_are_the_papers(params):
    assert params == DriveParams()                      # the file holds the defaults
    assert params.max_displacement == pytest.approx(8.7535e-6, rel=1e-5)   # 55 cm^3/rev
    assert params.max_displacement * 2 * math.pi == pytest.approx(55e-6)
    assert params.dcm_gain * 3.4 == pytest.approx(params.max_displacement)  # Ksv = Dmax/3.4 V
    assert params.displacement_gain == pytest.approx(1 / 3.4)
    assert (params.inertia, params.gas_volume, params.precharge, params.relief_pressure) == \
        (2.5, 0.020, 120 * BAR, 200 * BAR)
    assert (params.pump_off_pressure, params.pump_on_pressure) == (150 * BAR, 125 * BAR)
    assert (params.dcm_time_constant, params.viscous) == (0.3, 0.05)
    assert params.pump_speed == pytest.approx(1450 * RPM)
    # q1 = eta_v1 D1 n1 = 0.95 * 55 cm^3 * 1450 /min = 75.76 L/min
    assert params.pump_flow * 60e3 == pytest.approx(0.95 * 55e-3 * 1450, rel=1e-12)
    assert params.vector()[INDEX['pump_flow']] == params.pump_flow
    assert DriveParams.from_dict(params.to_dict()) == params
    again = DriveParams.from_dict(yaml.safe_load(yaml.safe_dump(params.to_dict())))
    assert again == params


def test_every_parameter_has_unit_source_and_the_natural_groups(params):
    for e in SPEC:
        assert e.unit and e.description, e.name
        if e.path is not None:
            assert '[S' in e.description or '[A' in e.description, e.name
    assert SPEC.recalibration_groups() == {
        'losses': ('leakage', 'loss_torque', 'loss_viscous', 'loss_torque_ratio'),
        'dcm': ('dcm_time_constant', 'dcm_gain', 'deadzone_positive', 'deadzone_negative',
                'deadzone_slope'),
        'friction': ('coulomb', 'static_friction', 'stribeck_speed', 'viscous'),
        'accumulator': ('gas_volume', 'polytropic_exponent')}


def test_kernel_constants_are_the_specs_indices():
    """Every parameter index of the kernel module is taken from the spec (no index numbered
    by hand) and the compiled kernels carry the spec's layout."""
    named = {}
    for node in ast.parse(inspect.getsource(k)).body:
        if isinstance(node, ast.Assign):
            t, v = node.targets[0], node.value
            names = t.elts if isinstance(t, ast.Tuple) else [t]
            vals = v.elts if isinstance(v, ast.Tuple) else [v]
            for a, b in zip(names, vals):
                if isinstance(b, ast.Subscript) and getattr(b.value, 'id', '') == 'INDEX':
                    named[a.id] = b.slice.value
    assert len(named) == len(SPEC.fields)
    for const, fld in named.items():
        assert getattr(k, const) == SPEC.index[fld], const
    assert k.N_PARAMS == len(SPEC.fields) and k._layout_key() == SPEC.layout_key


def test_parameter_file_errors_are_reported_together(params, tmp_path):
    data = params.to_dict()
    data['flywheel']['inertia'] = -1.0
    data['dcm']['gain'] = 'big'
    data['pump']['speed_typo'] = 1.0
    f = tmp_path / 'bad.yaml'
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ParameterError) as err:
        load_drive_params(f)
    msg = str(err.value)
    assert f'{f}: flywheel.inertia' in msg and "dcm.gain: 'big' is not a number" in msg
    assert 'pump.speed_typo: unknown key' in msg
    data = params.to_dict()
    data['pump']['on_pressure'] = 160 * BAR
    data['flywheel']['coulomb'] = 2.0
    with pytest.raises(ParameterError) as err:
        DriveParams.from_dict(data)
    assert 'on_pressure must be below' in str(err.value)
    assert 'must not exceed flywheel.static' in str(err.value)


# --- the laws, by hand ------------------------------------------------------------------

def test_dead_zone_is_eq_14(params):
    p = params.replace(deadzone_positive=0.3, deadzone_negative=-0.5,
                       deadzone_slope=1.2).vector()
    for u, want in ((0.0, 0.0), (0.29, 0.0), (0.3, 0.0), (-0.49, 0.0), (-0.5, 0.0),
                    (1.3, 1.2), (-1.5, -1.2), (3.0, 1.2 * 2.7)):
        assert k.deadzone(u, p) == pytest.approx(want, abs=1e-15), u


def test_torques_and_flows_are_eqs_1_to_6(params):
    """Motoring Ta = Ti - Tloss, pumping |Ta| = |Ti| + Tloss; q2 = Qi + Cs dp in both modes
    (leakage always from HP); the efficiencies (3)-(6) follow."""
    p = params.vector()
    ps, w = 145 * BAR, 80.0
    dp = ps - 5 * BAR
    for beta in (0.6, -0.6):
        ti = beta * DMAX * dp
        tloss = 2.0 + 0.02 * w + 0.03 * abs(ti)
        ta = k.shaft_torque(w, beta, ps, p)
        assert ta == pytest.approx(ti - tloss * math.tanh(w / 0.01), rel=1e-12)
        assert k.secondary_flow(w, beta, ps, p) == pytest.approx(beta * DMAX * w
                                                                 + 1.5e-12 * dp, rel=1e-12)
    # rotating backwards the losses still oppose the rotation
    assert k.shaft_torque(-w, 0.6, ps, p) == pytest.approx(
        0.6 * DMAX * dp + 2.0 + 0.02 * w + 0.03 * 0.6 * DMAX * dp, rel=1e-12)
    # pump mode (beta < 0, w > 0): eta_vP = 1 - Qloss/|Qi|, eta_tP = 1/(1 + Tloss/|Ti|)
    qi, ti = 0.6 * DMAX * w, 0.6 * DMAX * dp
    q2 = k.secondary_flow(w, -0.6, ps, p)
    ta = k.shaft_torque(w, -0.6, ps, p)
    assert -q2 / qi == pytest.approx(1 - 1.5e-12 * dp / qi, rel=1e-12)
    assert ti / -ta == pytest.approx(1 / (1 + (2 + 0.02 * w + 0.03 * ti) / ti), rel=1e-9)


def test_friction_is_eq_10_with_a_smooth_sign(params):
    p = params.vector()
    assert k.friction_torque(0.0, p) == 0.0                      # continuous through rest
    a = 0.05
    assert k.friction_torque(a, p) == pytest.approx(
        (1.0 + 0.5 / math.e) * math.tanh(5.0) + 0.05 * a, rel=1e-12)
    assert k.friction_torque(-100.0, p) == pytest.approx(-(1.0 + 0.05 * 100.0), rel=1e-12)
    # the smoothing: tanh(2.65) = 0.99 of the (Stribeck-decayed) level at 2.65 w_eps
    assert k.friction_torque(0.0265, p) == pytest.approx(
        0.99007 * (1.0 + 0.5 * math.exp(-0.53)) + 0.05 * 0.0265, rel=1e-5)


def test_accumulator_is_the_polytropic_gas_of_eq_8(params):
    p = params.vector()
    for ps in (120 * BAR, 125 * BAR, 150 * BAR, 200 * BAR):
        v = k.gas_volume_at(ps, p)
        assert v == pytest.approx(0.020 * (120 / (ps / BAR)) ** (1 / 1.4), rel=1e-12)
        assert k.hp_pressure(v, p) == pytest.approx(ps, rel=1e-12)
    assert k.gas_volume_at(150 * BAR, p) == pytest.approx(0.017053, rel=1e-4)   # 17.05 L
    # emptied accumulator: the line's stiffness, the pressure floored at pr
    assert k.hp_pressure(0.020 + 1e-6, p) == pytest.approx(120 * BAR - 1.5e6)
    assert k.hp_pressure(0.021, p) == 5 * BAR


# --- steady states ----------------------------------------------------------------------

def steady_speed(params, beta, dp, brake):
    """w where the motoring torque balances friction and brake, w >> a (eqs. (6), (10),
    (11)): Ti (1 - Cf) - T0 - Cv w = Tc + C w + Tb."""
    ti = beta * params.max_displacement * dp
    return ((ti * (1 - params.loss_torque_ratio) - params.loss_torque - params.coulomb
             - brake) / (params.loss_viscous + params.viscous))


def test_steady_speed_balances_motoring_torque_friction_and_brake(params):
    """Constant beta (u = 2.0 V -> beta = m (u - bp) / 3.4 = 0.5) and ps (140 bar over pr),
    50 N m brake: the hand-worked speed 91.95 rad/s (878 rpm) is an equilibrium, and 10 rad/s
    above it the speed decays with J / (Cv + C) = 35.7 s."""
    pc = constant_pressure(params)
    m = PressureCouplingDrive(pc)
    w_ss = steady_speed(pc, 0.5, 140 * BAR, 50.0)
    assert w_ss == pytest.approx(91.95, abs=0.01)
    x0 = m.initial_state(145 * BAR, speed=w_ss, displacement_ratio=0.5, pump_on=0)
    out = m.simulate(np.full(1000, 2.0), pump=0.0, brake=50.0, x0=x0)
    assert np.max(np.abs(out[0, :, k.BETA] - 0.5)) < 1e-12
    assert np.max(np.abs(out[0, :, k.W] - w_ss)) < 1e-6
    x0[0, k.W] = w_ss + 10.0
    out = m.simulate(np.full(500, 2.0), pump=0.0, brake=50.0, x0=x0)
    assert out[0, -1, k.W] - w_ss == pytest.approx(10.0 * math.exp(-1.0 * 0.07 / 2.5),
                                                   rel=1e-6)


def test_efficiencies_at_the_nominal_point(params):
    """The steady state at 1000 rpm against the paper's 50 N m brake with dp = 140 bar:
    beta = 0.508 by hand, and there eta_v = 0.957, eta_hm = 0.904 (the loss coefficients'
    purpose: about 0.95 and 0.9)."""
    pc = constant_pressure(params)
    w = 1000 * RPM
    ti = (2.0 + 1.0 + 50.0 + 0.07 * w) / 0.97
    beta = ti / (DMAX * 140 * BAR)
    assert beta == pytest.approx(0.5076, abs=1e-4)
    m = PressureCouplingDrive(pc)
    x0 = m.initial_state(145 * BAR, speed=w, displacement_ratio=beta, pump_on=0)
    u = 0.3 + 3.4 * beta                                  # holds beta (dead-zone, m = 1)
    out = m.simulate(np.full(500, u), pump=0.0, brake=50.0, x0=x0)
    assert np.max(np.abs(out[0, :, k.W] - w)) < 1e-6      # an equilibrium
    o = m.outputs(out[:, -1])
    eta_v = beta * DMAX * w / o['secondary_flow'][0]
    eta_hm = o['shaft_torque'][0] / o['ideal_torque'][0]
    assert eta_v == pytest.approx(0.957, abs=1e-3)
    assert eta_hm == pytest.approx(0.904, abs=1e-3)


def test_dcm_reaches_its_gain_through_the_dead_zone_and_stops_at_full_stroke(params):
    m = PressureCouplingDrive(params)
    for u, beta in ((0.25, 0.0), (-0.29, 0.0), (1.3, 1 / 3.4), (-2.0, -1.7 / 3.4)):
        out = m.simulate(np.full(2000, u), pump=0.0)         # 4 s = 13 tau
        assert out[0, -1, k.BETA] == pytest.approx(beta, abs=1e-5), u
        if beta:                                            # first order, tau = 0.3 s
            i = int(0.3 / 2e-3)
            assert out[0, i, k.BETA] == pytest.approx(beta * (1 - math.exp(-1)), rel=1e-6)
    # 10 V asks for beta = 9.7/3.4 = 2.85: beta stops at 1 exactly, at t = -0.3 ln(1 - 1/2.85)
    out = m.simulate(np.full(500, 10.0), pump=0.0)
    assert np.max(out[0, :, k.BETA]) == 1.0 and out[0, -1, k.BETA] == 1.0
    t_full = 2e-3 * np.argmax(out[0, :, k.BETA] >= 1.0)
    assert t_full == pytest.approx(-0.3 * math.log(1 - 3.4 / 9.7), abs=2.1e-3)
    out = m.simulate(np.full(500, -10.0), pump=0.0)
    assert np.min(out[0, :, k.BETA]) == -1.0


# --- pump hysteresis and relief ---------------------------------------------------------

def test_pump_switches_at_150_and_125_bar(params):
    """A flywheel too heavy to change speed (J = 1e6 kg m^2) at 100 rad/s with PM2 at full
    displacement draws q2 = 0.895 L/s; the pump delivers 1.263 L/s. Automatic P1: off at
    150 bar, on at 125 bar, in the substep that crosses the threshold (sampled here at every
    substep: the first sample past it, < 0.01 bar beyond); the time from 150 to 125 bar is
    the gas volume change over q2 (2.65 s by hand)."""
    heavy = params.replace(inertia=1e6)
    h = 2e-3 / params.substeps
    m = PressureCouplingDrive(heavy, control_period=h, substeps=1)
    x0 = m.initial_state(130 * BAR, speed=100.0, displacement_ratio=1.0, pump_on=1)
    out = m.simulate(np.full(int(24.0 / h), 4.0), pump=PUMP_AUTO, x0=x0)
    o = m.outputs(out)
    ps, on = o['hp_pressure'][0], o['pump_on'][0]
    off_at = np.flatnonzero(np.diff(on) < 0) + 1
    on_at = np.flatnonzero(np.diff(on) > 0) + 1
    assert len(off_at) >= 2 and len(on_at) >= 2
    assert np.all((ps[off_at] >= 150 * BAR) & (ps[off_at] < 150.01 * BAR))
    assert np.all((ps[on_at] <= 125 * BAR) & (ps[on_at] > 124.99 * BAR))
    assert np.all(ps[off_at - 1] < 150 * BAR) and np.all(ps[on_at - 1] > 125 * BAR)
    assert ps.max() < 150.01 * BAR and ps[off_at[0]:].min() > 124.99 * BAR
    p = heavy.vector()
    dv = k.gas_volume_at(125 * BAR, p) - k.gas_volume_at(150 * BAR, p)
    q2 = DMAX * 100.0 + 1.5e-12 * (137.5 - 5) * BAR
    first_on = on_at[on_at > off_at[0]][0]
    assert (first_on - off_at[0]) * h == pytest.approx(dv / q2, rel=0.01)
    assert dv / q2 == pytest.approx(2.65, abs=0.01)


def test_relief_caps_the_pressure_at_200_bar(params):
    """P1 forced on, PM2 idle: ps climbs to the relief valve's setting and settles where it
    spills the pump's flow less the leakage, 200 bar + (q1 - Cs dp) / Kr = 200.062 bar."""
    m = PressureCouplingDrive(params)
    out = m.simulate(np.zeros(3000), pump=1.0)               # 6 s from 140 bar
    o = m.outputs(out)
    plateau = 200 * BAR + (params.pump_flow - 1.5e-12 * 195 * BAR) / 2e-7
    assert plateau / BAR == pytest.approx(200.062, abs=1e-3)
    assert o['hp_pressure'].max() <= plateau + 1.0
    assert o['hp_pressure'][0, -1] == pytest.approx(plateau, abs=1.0)
    assert o['energy_relief'][0, -1] > 0
    # automatic P1 from the same start stops at 150 bar: the relief never opens
    auto = m.simulate(np.zeros(3000), pump=PUMP_AUTO)
    oa = m.outputs(auto)
    assert oa['hp_pressure'].max() < 150.01 * BAR and oa['energy_relief'].max() == 0.0


def test_regenerative_braking_recharges_the_accumulator(params):
    """Spun up to 300 rad/s, PM2 swung over centre to full displacement (u = -4 V): it pumps
    into HP, ps rises and the flywheel slows; the energy it returns is counted as
    recovered, more than 30 % of the kinetic energy the flywheel lost."""
    m = PressureCouplingDrive(params)
    x0 = m.initial_state(130 * BAR, speed=300.0, pump_on=0)
    out = m.simulate(np.full(2000, -4.0), pump=0.0, x0=x0)
    o = m.outputs(out)
    assert o['speed'][0, -1] < 150.0
    assert o['hp_pressure'][0, -1] > 140 * BAR
    assert o['energy_recovered'][0, -1] > 0.3 * 0.5 * 2.5 * (300 ** 2 - 150 ** 2)


# --- energy, convergence, substeps ------------------------------------------------------

def manoeuvre(params, substeps):
    """6 s: motoring at 3 V, then over centre at -3 V (braking, then reversing), then 0 V;
    20 N m brake; P1 automatic from 126 bar (it switches twice)."""
    m = PressureCouplingDrive(params, substeps=substeps)
    n = np.arange(3000)
    u = np.where(n < 1000, 3.0, np.where(n < 2000, -3.0, 0.0))
    return m, m.simulate(u, brake=20.0, x0=m.initial_state(126 * BAR, pump_on=0))


def test_accumulator_energy_balance(params):
    """The gas's energy change equals the integrated ps q: pump + recovered - drawn - relief,
    to 1e-9 of the energy that went through."""
    m, out = manoeuvre(params, params.substeps)
    d = gas_energy_change(m, out)[0]
    s = out[0]
    balance = s[:, k.E_PUMP] + s[:, k.E_RECOVERED] - s[:, k.E_DRAWN] - s[:, k.E_RELIEF]
    through = s[-1, k.E_PUMP] + s[-1, k.E_RECOVERED] + s[-1, k.E_DRAWN]
    assert s[-1, k.E_PUMP] > 1e4 and s[-1, k.E_RECOVERED] > 1e2 and s[-1, k.E_DRAWN] > 1e3
    assert np.max(np.abs(d - balance)) < 1e-9 * through


def test_rk4_converges_at_fourth_order_on_a_smooth_manoeuvre(params):
    """Away from the switching elements (pump off, |beta| < 1, w > 0, ps above the
    precharge), halving the substep cuts the error by ~16 (measured 16.3-18.4)."""
    dt, n = 0.1, 40
    u = 2.0 + np.sin(2 * np.pi * 0.25 * np.arange(n) * dt)

    def run(nsub):
        m = PressureCouplingDrive(params, control_period=dt, substeps=nsub)
        x0 = m.initial_state(150 * BAR, speed=50.0, displacement_ratio=0.5, pump_on=0)
        return m.simulate(u, pump=0.0, x0=x0)[0, :, :4]

    ref = run(512)
    errs = np.array([np.max(np.abs(run(ns) - ref), axis=0) for ns in (2, 4, 8)])
    ratios = errs[:-1] / errs[1:]
    assert np.all((ratios > 14.0) & (ratios < 19.0)), ratios


def test_default_substeps_are_near_a_fine_reference(params):
    """The packaged 8 substeps (0.25 ms) against 128 on a manoeuvre through zero speed with a
    brake and two pump switches: speed within 1e-3 rad/s, torque within 0.005 N m, ps within
    0.01 bar (the pump switches at the end of the substep that crosses the threshold: first
    order in h, measured 0.0036 bar); the stiffest rate (the smoothed torques at rest,
    1.15e3 1/s with 20 N m of brake) times h is well inside RK4's stability bound 2.78."""
    m, out = manoeuvre(params, params.substeps)
    _, ref = manoeuvre(params, 128)
    o, r = m.outputs(out), m.outputs(ref)
    assert o['speed'].min() < -10 and o['speed'].max() > 30      # through zero speed
    assert np.sum(np.abs(np.diff(o['pump_on'][0]))) == 2
    assert np.max(np.abs(o['speed'] - r['speed'])) < 1e-3
    assert np.max(np.abs(o['shaft_torque'] - r['shaft_torque'])) < 5e-3
    assert np.max(np.abs(o['hp_pressure'] - r['hp_pressure'])) < 0.01 * BAR
    rate = m.stiffness(brake=20.0)['friction_at_rest']
    assert rate == pytest.approx((1.5 + 2 + 0.03 * DMAX * 195 * BAR + 20) / (0.01 * 2.5))
    assert rate * 2e-3 / params.substeps < 0.5


def test_a_braked_flywheel_at_rest_stays_at_rest(params):
    """50 N m of brake against a torque PM2 cannot overcome (beta = 0.2 at 140 bar: Ti =
    24.5 N m): the smooth sign lets it creep where the smoothed opposing torques balance Ti,
    (Tb + T0 + Cf Ti + Tc + (Ts - Tc) exp(-w/a)) tanh(w/w_eps) + C w = Ti, w = 0.0049 rad/s
    (0.05 rpm) by bisection of that hand-written balance; settled after 2 s."""
    m = PressureCouplingDrive(constant_pressure(params))
    x0 = m.initial_state(145 * BAR, displacement_ratio=0.2, pump_on=0)
    out = m.simulate(np.full(1000, 0.3 + 0.68), pump=0.0, brake=50.0, x0=x0)
    w = out[0, :, k.W]
    ti = 0.2 * DMAX * 140 * BAR

    def balance(v):
        t = math.tanh(v / 0.01)
        return ti - (50 + 2 + 0.02 * v + 0.03 * ti + 1 + 0.5 * math.exp(-v / 0.05)) * t \
            - 0.05 * v
    lo, hi = 0.0, 0.01
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if balance(mid) > 0 else (lo, mid)
    assert lo == pytest.approx(0.0049, abs=1e-4)
    assert np.all(np.isfinite(w)) and w.min() >= 0.0 and w.max() < 0.015
    assert w[-1] == pytest.approx(lo, rel=1e-6)


# --- batches and inputs -----------------------------------------------------------------

def test_batch_members_are_independent_and_equal_to_single_runs(params):
    sets = [params, params.replace(inertia=4.0, leakage=3e-12),
            params.replace(deadzone_positive=0.5, polytropic_exponent=1.2)]
    n = 800
    rng = np.random.default_rng(3)
    u = rng.uniform(-4, 4, (3, n))
    brake = np.stack([np.zeros(n), np.full(n, 20.0), np.linspace(0, 50, n)])
    pump = np.array([[PUMP_AUTO], [1.0], [0.0]])
    batch = PressureCouplingDrive(sets)
    x0 = batch.initial_state([126 * BAR, 140 * BAR, 149 * BAR], speed=[0.0, 10.0, -5.0],
                             pump_on=[0, 1, 0])
    out = batch.simulate(u, pump=pump, brake=brake, x0=x0)
    for i, p in enumerate(sets):
        one = PressureCouplingDrive(p)
        single = one.simulate(u[i], pump=pump[i, 0], brake=brake[i], x0=x0[i])
        assert np.array_equal(out[i], single[0]), i
    # a member's own inputs do not leak into the others
    u2 = u.copy()
    u2[1] = 0.0
    out2 = batch.simulate(u2, pump=pump, brake=brake, x0=x0)
    assert np.array_equal(out2[0], out[0]) and np.array_equal(out2[2], out[2])
    assert not np.array_equal(out2[1], out[1])
    # step() agrees with simulate() bit for bit
    batch.states = x0.copy()
    for j in range(50):
        batch.step(u[:, j], pump=pump[:, 0], brake=brake[:, j])
    assert np.array_equal(batch.states, out[:, 50])


def test_bad_inputs_are_refused_and_out_of_range_voltages_clipped(params):
    m = PressureCouplingDrive(params)
    m.reset()
    before = m.states.copy()
    for kwargs in ({'u': math.nan}, {'u': 1.0, 'brake': math.inf}, {'u': 1.0, 'brake': -1.0},
                   {'u': 1.0, 'pump': 0.5}, {'u': 1.0, 'tau_ext': math.nan},
                   {'u': 1.0, 'pump': math.nan}):
        with pytest.raises(ValueError):
            m.step(**kwargs)
        with pytest.raises(ValueError):
            m.step_one(**kwargs)
        assert np.array_equal(m.states, before) and m.time == 0.0
    hi = m.simulate(np.full(200, 100.0), pump=0.0)
    at = m.simulate(np.full(200, 10.0), pump=0.0)
    assert np.array_equal(hi, at)
    # the kernel's own guard: a non-finite input counts as the neutral one
    p = params.vector()
    s_nan = m.initial_state()[0]
    s_zero = s_nan.copy()
    k.rk4_period(s_nan, np.array([math.nan, math.nan, math.nan, math.nan]), p, 2e-3, 8)
    k.rk4_period(s_zero, np.array([0.0, PUMP_AUTO, 0.0, 0.0]), p, 2e-3, 8)
    assert np.array_equal(s_nan, s_zero)


def test_sensors_read_through_a_12_bit_converter(params):
    m = PressureCouplingDrive(params)
    x = m.initial_state(140 * BAR, speed=50.0, displacement_ratio=0.5)
    exact = DriveSensors(params, noise=False).measure(x[0], m.vector[0])
    step = 250 * BAR / 4096
    assert exact['hp_pressure'] == pytest.approx(round(140 * BAR / step) * step)
    assert abs(exact['speed'] - 50.0) <= 2 * 3000 * RPM / 4096 / 2
    o = m.outputs(x)
    assert abs(exact['torque'] - o['shaft_torque'][0]) <= 400 / 4096 / 2 + 1e-12
    noisy = [DriveSensors(params, seed=s).measure(x[0], m.vector[0])['hp_pressure']
             for s in range(200)]
    assert np.std(noisy) == pytest.approx(0.2 * BAR, rel=0.25)


def test_step_one_is_step_for_one_member(params):
    a, b = PressureCouplingDrive(params), PressureCouplingDrive(params)
    a.reset(hp_pressure=126 * BAR)
    b.reset(hp_pressure=126 * BAR)
    for j in range(300):
        u = 3.0 if j < 150 else -12.0
        a.step(u, pump=PUMP_AUTO, brake=5.0)
        b.step_one(u, PUMP_AUTO, 5.0)
    assert np.array_equal(a.states, b.states) and a.time == b.time
