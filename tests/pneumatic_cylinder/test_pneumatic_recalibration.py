"""A nominal file that is merely off is re-calibrated, never blamed on an effect (pneumatic
cylinder).

For each natural group of identifiable base parameters of the cylinder (the parameter spec's
re-calibration groups: the friction of eq. (6), Fsf, Fcf, Cvf; the valve's capacity and
underlap of (B8)-(B9)), the nominal file's values are 25 % and 15 % too low and too high while
the "measured" cylinder (the packaged model, recorded in-process with the objects the nodes
run, as in test_pneumatic_identification.py) has no effect. The diagnosis names no effect, and
every parameter whose error the data show is re-calibrated to within 5 % of the truth.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from hydro_controllers.excitation import make_experiment, packaged_experiment_file
from hydro_controllers.trajectories import make_trajectory
from hydro_identification.diagnosis import Diagnoser
from hydro_identification.models import ident_model
from hydro_plants.pneumatic_cylinder import load_pneumatic_params
from hydro_plants.pneumatic_cylinder.adapter import PneumaticAdapter
from hydro_plants.pneumatic_cylinder.params import SPEC
from hydro_scenarios.inprocess import run_lockstep
from hydro_scenarios.pneumatic_cylinder import experiment as pn

MACHINE = 'pneumatic_cylinder'
MODEL = ident_model(MACHINE)
GROUPS = SPEC.recalibration_groups()
FACTORS = (0.75, 0.85, 1.15, 1.25)


@pytest.fixture(scope='module')
def record():
    """8 s of the packaged excitation on the packaged cylinder (no effect)."""
    true = load_pneumatic_params()
    adapter = PneumaticAdapter(None, None, 1.0 / pn.RATE, seed=21, params=true)
    run = run_lockstep(adapter, make_experiment('excitation',
                                                str(packaged_experiment_file(MACHINE))),
                       make_trajectory(pn.trajectory_spec('sine_0.5Hz')), 8.0, pn.RATE)
    uni = SimpleNamespace(period=1.0 / pn.RATE, t=np.asarray(run['t']), values={
        'position': np.asarray(run['position']), 'command': np.asarray(run['command']),
        'chamber_a_pressure': np.asarray(run['pressure_chamber_a']),
        'chamber_b_pressure': np.asarray(run['pressure_chamber_b'])})
    return uni, true


# With the nominal friction of eq. (6) too high, the joint least-squares fit of Fsf, Fcf and
# Cvf stalls (stick decisions flip under its finite differences); the diagnosis's compass
# search continues it (Diagnoser._unstall), so these cases are ordinary ones now.
CASES = [(g, f) for g in sorted(GROUPS) for f in FACTORS]


@pytest.mark.parametrize('group, factor', CASES)
def test_a_miscalibrated_group_is_recalibrated_and_nothing_is_named(record, group, factor):
    uni, true = record
    members = GROUPS[group]
    right = {m: MODEL.param_value(true, m) for m in members}
    off = MODEL.with_values(true, {m: factor * v for m, v in right.items()})
    cond = MODEL.condition(uni, off)
    sim = MODEL.simulator(off, cond, uni.period, 2.0, burn_in_s=0.5)
    dg = Diagnoser(sim, cond['measured'], cond['u'], cond['qd'])
    off_gap = max(dg.gaps().values())
    true_gap = max(dg.gaps(list(members), [right[m] for m in members]).values())
    visible = [m for m in members if max(dg.gaps([m], [right[m]]).values()) < 0.98 * off_gap]
    res = dg.run(MODEL.candidates(off), max_effects=2)
    assert res['effects'] == [], [(c.name, c.values) for c in res['effects']]
    if off_gap > 1.1 * true_gap:
        assert visible
        for m in visible:
            est = res['fixed'].get(m, factor * right[m])
            assert est == pytest.approx(right[m], rel=0.05), (m, est, right[m], res['fixed'])
        assert max(res['gap_after'].values()) < 1.1 * true_gap
