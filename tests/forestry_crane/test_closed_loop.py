"""In-process closed loop, metrics, and the paper's claims checked in simulation.

The controllers always use their packaged parameter files (nominal model); the plant is the
nominal parameter set or its 'perturbed' preset (seed 000 Sect. 5: telescope 70 % out, outer
boom moved, 130 kg logs). What holds and what does not (see the parameter files' comments):

* every SMC family tracks far better than PID, nominal and perturbed (holds);
* smc1_sd vs smc1 at their tuned gains: less chattering at similar RMSE (holds, modestly:
  about 10 %); against the discontinuous switching of (A24) (phi -> 0) the state-dependent
  gain of (A25) removes most of the chattering (holds strongly); from an initial offset
  smc1_sd settles faster (holds, as the paper's Fig. 11);
* smc2_sd vs smc2 at their tuned gains: chattering and RMSE about equal -- a reduction of
  chattering by (A29) is *not* reproduced: the tuned super-twisting gains are small and the
  command's total variation comes from estimator noise through the model inversion, common to
  both; the test asserts only that (A29) does not make it worse.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydro_plants.forestry_crane import ForestryCrane, load_crane_params
from hydro_plants.machines import make_adapter
from hydro_controllers.metrics import (chattering_index, max_abs_error, pressure_oscillation,
                                       rmse, settling_band, settling_time, tracking_metrics)
from hydro_controllers.registry import families, make_controller
from hydro_controllers.trajectories import Constant, default_trajectory
from hydro_scenarios.inprocess import run_lockstep

M = 'forestry_crane'
FAMILIES = families(M)
PRESETS = ('nominal', 'perturbed')
_CACHE: dict = {}


def crane(preset=None, seed=0, load=None):
    return make_adapter(M, params_file=None, preset=preset, control_period=1e-3, seed=seed,
                        load=load)


def _run(family: str, preset: str, seed: int = 0, offset: float = 0.0, overrides=None,
         duration: float | None = None):
    key = (family, preset, seed, offset, repr(overrides), duration)
    if key not in _CACHE:
        traj = default_trajectory(M)
        _CACHE[key] = run_lockstep(
            crane(preset, seed), make_controller(family, machine=M, overrides=overrides), traj,
            duration or traj.duration, 1000.0, diagnostics=True,
            initial_position=traj.start + offset)
    return _CACHE[key]


def _metrics(*args, **kwargs):
    return tracking_metrics(_run(*args, **kwargs))


# --- metrics -------------------------------------------------------------------------------

def test_metric_definitions():
    e = np.array([0.0, 3.0, -4.0, 0.0])
    assert rmse(e) == pytest.approx(2.5)
    assert max_abs_error(e) == 4.0
    assert chattering_index(np.array([0.0, 1.0, 0.0, 0.5]), duration=2.0) == pytest.approx(1.25)
    assert chattering_index(np.zeros(10), dt=1e-3) == 0.0
    t = np.arange(0.0, 2.0, 0.1)
    err = np.where(t < 0.75, 1.0, 0.01)
    assert settling_time(t, err, 0.1) == pytest.approx(0.8)
    assert settling_time(t, np.zeros_like(t), 0.1) == 0.0
    assert settling_time(t, np.ones_like(t), 0.1) == math.inf
    assert settling_time(t, err, 0.1, t_from=0.5) == pytest.approx(0.3)
    assert settling_band(np.array([0.0, 0.4, 0.1])) == pytest.approx(0.008)
    # band-pass RMS: a 5 Hz sine of amplitude 1e5 Pa on a slow ramp and a 0.5 Hz swing
    t = np.arange(0.0, 10.0, 1e-3)
    p = 2e6 + 1e5 * t + 5e5 * np.sin(2 * np.pi * 0.5 * t) + 1e5 * np.sin(2 * np.pi * 5 * t)
    assert pressure_oscillation(t, p) == pytest.approx(1e5 / math.sqrt(2), rel=0.02)
    assert pressure_oscillation(t, p, f_low=2.0, f_high=4.0) < 2e3


# --- the runner ----------------------------------------------------------------------------

def test_runner_follows_the_lockstep_protocol():
    """Command computed from the measurement at t_k is applied over [t_k, t_k+1): replaying
    the recorded commands open loop reproduces the recorded states exactly."""
    params = load_crane_params()
    run = run_lockstep(crane(seed=1), make_controller('smc1_sd', machine=M),
                       default_trajectory(M), 1.5, 1000.0, diagnostics=True,
                       initial_position=0.02)
    n = len(run['t'])
    assert n == 1500 and run['t'][1] - run['t'][0] == pytest.approx(1e-3)
    assert run['true_position'][0] == 0.02 and run['reference'][0] == 0.0
    replay = ForestryCrane(params)
    x0 = replay.reset(0.02)
    states = replay.simulate(run['command'], x0=x0)[0]
    np.testing.assert_array_equal(states[:n, 0], run['true_position'])
    np.testing.assert_array_equal(states[:n, 2], run['true_chamber_a_pressure'])
    # measurements are the sensor model of the true state: quantised, within one count
    res = 2 * math.pi / params.encoder_counts_per_rev
    d = run['true_position'] - run['position']
    assert np.all((d >= 0) & (d < res))
    for key in ('command', 'true_chamber_b_pressure', 'pressure_chamber_a', 'error', 'diag_s',
                'diag_qd_hat'):
        assert len(run[key]) == n


def test_runner_applies_the_load():
    traj = Constant(0.1)
    base = run_lockstep(crane(), make_controller('pid', machine=M), traj, 1.0, 1000.0,
                        initial_position=0.1)
    loaded = run_lockstep(crane(load='step:torque=-3000,start=0.2'),
                          make_controller('pid', machine=M), traj, 1.0, 1000.0,
                          initial_position=0.1)
    # chamber A carries the extra 3 kN m (about 1 MPa through J AA), the boom dips and recovers
    assert loaded['true_chamber_a_pressure'][600] > base['true_chamber_a_pressure'][600] + 0.5e6
    assert loaded['true_position'][250] < base['true_position'][250]
    assert abs(loaded['true_position'][-1] - 0.1) < 5e-3
    assert np.array_equal(loaded['true_position'][:200], base['true_position'][:200])


@pytest.mark.parametrize('preset', PRESETS)
def test_estimator_velocity_in_closed_loop(preset):
    run = _run('smc1_sd', preset)
    ev = run['diag_qd_hat'] - run['true_velocity']
    assert float(np.sqrt(np.mean(ev ** 2))) < 0.02          # rad/s
    assert float(np.max(np.abs(run['diag_q_hat'] - run['true_position']))) < 2e-3


# --- the paper's claims in simulation --------------------------------------------------------

@pytest.mark.parametrize('preset', PRESETS)
def test_every_smc_family_tracks_better_than_pid(preset):
    pid = _metrics('pid', preset)
    for family in [f for f in FAMILIES if f != 'pid']:
        m = _metrics(family, preset)
        assert m['rmse'] < 0.2 * pid['rmse'], (family, m['rmse'], pid['rmse'])
        assert m['max_error'] < 0.3 * pid['max_error'], family
        assert m['rmse'] < 2e-3                    # rad: within about one encoder count
        assert m['settling_time'] == 0.0           # never leaves the 2 % band


@pytest.mark.parametrize('preset', PRESETS)
def test_smc1_sd_reduces_chattering_with_similar_tracking(preset):
    base = _metrics('smc1', preset)
    sd = _metrics('smc1_sd', preset)
    assert sd['chattering'] < 0.95 * base['chattering']
    assert sd['rmse'] < 1.25 * base['rmse']


def test_state_dependent_gain_removes_discontinuous_switching_chattering():
    """(A24) with a discontinuous switching function (phi -> 0, k above the uncertainty
    bound) chatters; the state-dependent gain (A25) removes most of it at similar accuracy."""
    sgn_smc = _metrics('smc1', 'perturbed', overrides={'gains': {'phi': 0.01}})
    sd = _metrics('smc1_sd', 'perturbed')
    assert sd['chattering'] < 0.2 * sgn_smc['chattering']
    assert sd['rmse'] < 1.25 * sgn_smc['rmse']


@pytest.mark.parametrize('preset', PRESETS)
def test_smc1_sd_settles_faster_from_an_offset(preset):
    base = _metrics('smc1', preset, offset=0.05)
    sd = _metrics('smc1_sd', preset, offset=0.05)
    assert sd['settling_time'] < 0.85 * base['settling_time']
    assert sd['chattering'] < base['chattering']


@pytest.mark.parametrize('preset', PRESETS)
def test_smc2_sd_does_not_worsen_chattering(preset):
    """What holds for (A29): about the same chattering and tracking as smc2 (not less)."""
    base = _metrics('smc2', preset)
    sd = _metrics('smc2_sd', preset)
    assert sd['chattering'] < 1.05 * base['chattering']
    assert sd['rmse'] < 1.25 * base['rmse']
