"""A machine's parameters are declared once (hydro_plants.paramspec): the vector's indices,
the kernels' index constants, the parameter file's reading (per-field errors, unknown keys
refused) and writing, and identification's defaults all derive from one ParameterSpec."""
from __future__ import annotations

import ast
import importlib
import inspect
import math
import os
import subprocess
import sys
import textwrap
from types import SimpleNamespace

import pytest
import yaml

from hydro_plants.paramfile import ParameterError, load_yaml
from hydro_plants.paramspec import (ANY, NONNEGATIVE, POSITIVE, Bounds, Parameter,
                                    ParameterSpec, between)

# machine -> params module, its parameter-set class and loader, kernels module, the kernels'
# state-layout constants (the only upper-case ints of a kernel module that are not parameter
# indices) and the vector entries whose value is the file's value transformed
MACHINES = {
    'forestry_crane': dict(
        params='hydro_plants.forestry_crane.params', cls='CraneParams',
        load='load_crane_params', kernels='hydro_plants.forestry_crane.kernels',
        states={'Q', 'QD', 'PA', 'PB', 'SPOOL', 'READING', 'TAU_K', 'DEFL_RATE', 'N_STATES',
                'N_PHYSICAL'},
        scaled=set()),
    'pneumatic_cylinder': dict(
        params='hydro_plants.pneumatic_cylinder.params', cls='PneumaticParams',
        load='load_pneumatic_params', kernels='hydro_plants.pneumatic_cylinder.kernels',
        states={'N_STATES'},
        scaled={'static_friction', 'coulomb_friction', 'viscous_friction'}),
    'pressure_coupling_drive': dict(
        params='hydro_plants.pressure_coupling_drive.params', cls='DriveParams',
        load='load_drive_params', kernels='hydro_plants.pressure_coupling_drive.kernels',
        states={'THETA', 'W', 'BETA', 'VGAS', 'PUMP', 'E_PUMP', 'E_DRAWN', 'E_RECOVERED',
                'E_RELIEF', 'N_STATES', 'IN_U', 'IN_PUMP', 'IN_BRAKE', 'IN_TAU', 'N_INPUTS',
                'OUT_SPEED', 'OUT_ANGLE', 'OUT_TA', 'OUT_TI', 'OUT_PS', 'OUT_PR', 'OUT_Q1',
                'OUT_Q2', 'OUT_QR', 'OUT_PUMP', 'OUT_BETA', 'OUT_EACC', 'OUT_E_PUMP',
                'OUT_E_DRAWN', 'OUT_E_RECOVERED', 'OUT_E_RELIEF', 'N_OUTPUTS', 'WIN_THETA',
                'WIN_W', 'WIN_BETA', 'WIN_PS', 'WIN_PUMP', 'WIN_TA', 'N_WIN',
                'REPLAY_FINE_PERIODS'},       # (a step count of the history replay)
        scaled=set()),
}
# the identification tables as they were written by hand before the spec (results must not
# change): output-error defaults and re-calibration candidates
IDENT_TABLES = {
    'forestry_crane': (
        {'bulk_modulus': (0.4, 1.5), 'flow_gain_extend': (0.3, 3.0),
         'flow_gain_retract': (0.3, 3.0), 'coulomb': (0.0, 4.0), 'viscous': (0.1, 4.0)},
        # every identifiable base parameter: its recalibration range, else its search range,
        # else the default (0.5, 2); a search range from 0 keeps the default's low end
        {'th1': ('kg m^2', 0.5, 2.0), 'th2': ('kg m', 0.5, 2.0), 'th3': ('kg m', 0.5, 2.0),
         'th4': ('kg m^2', 0.5, 2.0), 'bulk_modulus': ('Pa', 0.6, 1.5),
         'flow_gain_extend': ('m^3/(s sqrt(Pa))', 0.6, 1.5),
         'flow_gain_retract': ('m^3/(s sqrt(Pa))', 0.3, 3.0),
         'internal_leakage': ('m^3/(s Pa)', 0.5, 2.0),
         'external_leakage': ('m^3/(s Pa)', 0.5, 2.0),
         'chamber_b_capacitance': ('m^3/Pa', 0.5, 2.0),
         'chamber_b_resistance': ('Pa s/m^3', 0.5, 2.0), 'coulomb': ('N m', 0.5, 4.0),
         'coulomb_asymmetry': ('N m', 0.5, 2.0), 'viscous': ('N m s/rad', 0.1, 4.0),
         'viscous_asymmetry': ('N m s/rad', 0.5, 2.0)},
        {'rigid_body': ('th1', 'th2', 'th3', 'th4'),
         'flow_gains': ('flow_gain_extend', 'flow_gain_retract'),
         'leakage': ('internal_leakage', 'external_leakage'),
         'chamber_b': ('chamber_b_capacitance', 'chamber_b_resistance'),
         'friction': ('coulomb', 'coulomb_asymmetry', 'viscous', 'viscous_asymmetry')}),
    'pneumatic_cylinder': (
        {'static_friction': (0.4, 2.0), 'coulomb_friction': (0.3, 2.0),
         'viscous_friction': (0.2, 4.0), 'max_conductance': (0.5, 2.0), 'underlap': (0.3, 3.0)},
        {'static_friction': ('N', 0.4, 2.0), 'coulomb_friction': ('N', 0.3, 2.0),
         'viscous_friction': ('N s/m', 0.2, 4.0), 'max_conductance': ('m^3/(s Pa)', 0.6, 1.5),
         'underlap': ('1', 0.5, 2.0)},
        {'friction': ('static_friction', 'coulomb_friction', 'viscous_friction'),
         'valve': ('max_conductance', 'underlap')}),
    # the drive's, as its spec declares them (no hand-written tables came before it)
    'pressure_coupling_drive': (
        {'leakage': (0.3, 3.0), 'loss_torque': (0.5, 2.0), 'loss_viscous': (0.5, 2.0),
         'loss_torque_ratio': (0.5, 2.0), 'dcm_time_constant': (0.5, 2.0),
         'dcm_gain': (0.7, 1.4), 'deadzone_positive': (0.5, 2.0),
         'deadzone_negative': (0.5, 2.0), 'inertia': (0.7, 1.4), 'coulomb': (0.5, 2.0),
         'static_friction': (0.7, 3.0), 'viscous': (0.5, 2.0), 'gas_volume': (0.7, 1.4)},
        {'leakage': ('m^3/(s Pa)', 0.3, 3.0), 'loss_torque': ('N m', 0.5, 2.0),
         'loss_viscous': ('N m s/rad', 0.5, 2.0), 'loss_torque_ratio': ('1', 0.5, 2.0),
         'dcm_time_constant': ('s', 0.5, 2.0), 'dcm_gain': ('m^3/(rad V)', 0.7, 1.4),
         'deadzone_positive': ('V', 0.5, 2.0), 'deadzone_negative': ('V', 0.5, 2.0),
         'deadzone_slope': ('1', 0.5, 2.0), 'inertia': ('kg m^2', 0.7, 1.4),
         'coulomb': ('N m', 0.5, 2.0), 'static_friction': ('N m', 0.7, 3.0),
         'stribeck_speed': ('rad/s', 0.5, 2.0), 'viscous': ('N m s/rad', 0.5, 2.0),
         'gas_volume': ('m^3', 0.7, 1.4), 'polytropic_exponent': ('1', 0.5, 2.0)},
        {'losses': ('leakage', 'loss_torque', 'loss_viscous', 'loss_torque_ratio'),
         'dcm': ('dcm_time_constant', 'dcm_gain', 'deadzone_positive', 'deadzone_negative',
                 'deadzone_slope'),
         'friction': ('coulomb', 'static_friction', 'stribeck_speed', 'viscous'),
         'accumulator': ('gas_volume', 'polytropic_exponent')}),
}


def params_module(machine):
    """The machine's params module, with its class (CLS) and loader (LOAD)."""
    m = MACHINES[machine]
    mod = importlib.import_module(m['params'])
    return SimpleNamespace(SPEC=mod.SPEC, INDEX=mod.INDEX, VECTOR_FIELDS=mod.VECTOR_FIELDS,
                           EFFECT_FIELDS=mod.EFFECT_FIELDS, PACKAGED_FILE=mod.PACKAGED_FILE,
                           CLS=getattr(mod, m['cls']), LOAD=getattr(mod, m['load']),
                           SCALED=m['scaled'])


def numbers(data):
    """``data`` with number-like strings as floats (YAML 1.1 reads 1.0e4 as a string)."""
    if isinstance(data, dict):
        return {k: numbers(v) for k, v in data.items()}
    if isinstance(data, list):
        return [numbers(v) for v in data]
    if isinstance(data, str):
        try:
            return float(data)
        except ValueError:
            return data
    return data


def lookup(data, path):
    node = data
    for key in path.split('.'):
        if not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return node


# --- the generic spec ------------------------------------------------------------------------

SMALL = ParameterSpec((
    Parameter('gain', 'valve.gain', 'm^3/s', 1.0, POSITIVE, 'valve gain', identifiable=True,
              search=(0.5, 2.0), recalibration=(0.8, 1.25)),
    Parameter('ratio', 'valve.ratio', '1', 0.5, between(0.0, 1.0), 'a ratio'),
    Parameter('area', None, 'm^2', None, ANY, 'derived from the bore'),
    Parameter('bore', 'cylinder.bore', 'm', 0.02, POSITIVE, 'bore', vector=False),
    Parameter('steps', 'simulation.steps', '1', 10, between(1, 100), 'steps', vector=False,
              integer=True),
    Parameter('th', 'identified.th', 'kg', None, POSITIVE, 'identified or derived'),
    Parameter('th_b', 'identified.th_b', 'kg', None, POSITIVE, 'identified or derived'),
    Parameter('leak', 'leak', 'm^3/(s Pa)', 0.0, NONNEGATIVE, 'top-level entry'),
), layout=('model', 'cylinder', 'valve'), other_keys=('model', 'cylinder.notes'))


def test_the_vector_is_the_declaration_order_and_the_file_follows_the_layout():
    assert SMALL.fields == ('gain', 'ratio', 'area', 'th', 'th_b', 'leak')
    assert SMALL.index == {n: i for i, n in enumerate(SMALL.fields)}
    assert SMALL.defaults == {'gain': 1.0, 'ratio': 0.5, 'bore': 0.02, 'steps': 10,
                              'leak': 0.0}
    values, errors = SMALL.read({}, 'f.yaml')
    assert errors == [] and values == SMALL.defaults     # no all-or-nothing section given
    out = SMALL.write(values, {'model': 'm', 'cylinder.notes': 'x'})
    assert list(out) == ['model', 'cylinder', 'valve', 'simulation', 'leak']
    assert out == {'model': 'm', 'cylinder': {'bore': 0.02, 'notes': 'x'},
                   'valve': {'gain': 1.0, 'ratio': 0.5}, 'simulation': {'steps': 10},
                   'leak': 0.0}
    assert isinstance(out['simulation']['steps'], int)
    assert SMALL.identification_bounds() == {'gain': (0.5, 2.0)}
    assert SMALL.recalibration() == {'gain': ('m^3/s', 0.8, 1.25)}


def test_per_field_errors_name_the_source_and_the_path():
    _, errors = SMALL.read({'valve': {'gain': 'abc', 'ratio': 1.5}, 'leak': -1,
                            'simulation': {'steps': 2.5}, 'cylinder': {'bore': float('nan')},
                            'identified': {'th': 3.0}}, 'bad.yaml')
    assert sorted(errors) == sorted([
        "bad.yaml: valve.gain: 'abc' is not a number",
        'bad.yaml: valve.ratio: 1.5 is above 1',
        'bad.yaml: leak: -1.0 is below 0',
        'bad.yaml: simulation.steps: 2.5 must be a whole number',
        'bad.yaml: cylinder.bore: nan is not finite',
        'bad.yaml: identified.th_b: missing'])       # all or nothing
    _, errors = SMALL.read({'valve': {'gain': 0.0}, 'leak': True}, 'b.yaml')
    assert errors == ['b.yaml: valve.gain: 0.0 must be > 0', 'b.yaml: leak: True is not a number']


def test_unknown_keys_and_non_mappings_are_refused():
    _, errors = SMALL.read({'valve': {'gian': 1.0}, 'valves': {}, 'cylinder': 3,
                            'model': 'm'}, 'u.yaml')
    assert sorted(errors) == sorted([
        'u.yaml: valve.gian: unknown key; known: gain, ratio',
        'u.yaml: valves: unknown key; known: model, cylinder, valve, simulation, identified, '
        'leak',
        'u.yaml: cylinder: must be a mapping'])
    values, errors = SMALL.read({'cylinder': {'notes': [1, 2]}, 'valve': None}, 'ok.yaml')
    assert errors == [] and values['gain'] == 1.0          # other keys are not read


@pytest.mark.parametrize('make, message', [
    (lambda: Bounds(2.0, 1.0), 'empty range'),
    (lambda: Bounds(1.0, 1.0, lo_open=True), 'empty range'),
    (lambda: Bounds(math.nan, 1.0), 'not numbers'),
    (lambda: Parameter('x', 'x', '1', 2.0, between(0.0, 1.0)), 'outside its bounds'),
    (lambda: Parameter('x', 'x', '1', -1.0, POSITIVE), 'outside its bounds'),
    (lambda: Parameter('x', 'x', '1', math.inf), 'not a finite number'),
    (lambda: Parameter('x', 'x', '1', 1.5, ANY, integer=True), 'whole number'),
    (lambda: Parameter('x', None, '1', 1.0), 'derived entry'),
    (lambda: Parameter('x', 'x', '1', 1.0, search=(0.5, 2.0)), 'not identifiable'),
    (lambda: Parameter('x', 'x', '1', 1.0, identifiable=True, search=(2.0, 0.5)), 'low < high'),
    (lambda: Parameter('x', 'a..b', '1', 1.0), 'dotted path'),
    (lambda: ParameterSpec([Parameter('x', 'a.x', '1', 1.0), Parameter('x', 'a.y', '1', 1.0)]),
     "duplicate parameter name 'x'"),
    (lambda: ParameterSpec([Parameter('x', 'a.x', '1', 1.0), Parameter('y', 'a.x', '1', 1.0)]),
     "duplicate path 'a.x'"),
    (lambda: ParameterSpec([Parameter('x', 'a', '1', 1.0), Parameter('y', 'a.y', '1', 1.0)]),
     'both a value and the section'),
    (lambda: ParameterSpec([Parameter('x', 'a.x', '1', 1.0)], layout=('b',)), 'layout'),
])
def test_bad_declarations_are_refused_when_the_spec_is_built(make, message):
    with pytest.raises(ValueError, match=message):
        make()


# --- the machines ------------------------------------------------------------------------------

@pytest.mark.parametrize('machine', sorted(MACHINES))
def test_the_packaged_file_round_trips_through_the_spec(machine):
    mod = params_module(machine)
    data = load_yaml(mod.PACKAGED_FILE)
    values, errors = mod.SPEC.read(data, str(mod.PACKAGED_FILE))
    assert errors == []
    other = {k: lookup(data, k) for k in mod.SPEC.other_keys if lookup(data, k) is not None}
    written = mod.SPEC.write(values, other)
    assert numbers(written) == numbers(data)
    assert mod.SPEC.read(written, 'again')[0] == values
    # and the parameter set's own round trip (with effects on)
    p = mod.CLS.from_dict(data, 'packaged')
    assert mod.CLS.from_dict(p.to_dict()) == p
    fx = mod.EFFECT_FIELDS[0]
    on = p.replace(**{fx: mod.SPEC[fx].bounds.hi})
    again = mod.CLS.from_dict(yaml.safe_load(yaml.safe_dump(on.to_dict())))
    assert again == on and again.vector()[mod.INDEX[fx]] == mod.SPEC[fx].bounds.hi


@pytest.mark.parametrize('machine', sorted(MACHINES))
def test_every_file_entry_is_a_parameter_set_default(machine):
    mod = params_module(machine)
    p = mod.CLS()
    v = p.vector()
    assert len(v) == len(mod.VECTOR_FIELDS) == len(mod.INDEX)
    for e in mod.SPEC:
        if e.vector and e.path is not None and e.default is not None and e.effect is None:
            assert v[mod.INDEX[e.name]] == e.default or e.name in mod.SCALED, e.name
        if e.effect is not None:
            assert v[mod.INDEX[e.name]] == e.default, e.name        # neutral
    values, _ = mod.SPEC.read({}, 'empty')
    assert values == mod.SPEC.defaults


@pytest.mark.parametrize('machine', sorted(MACHINES))
def test_parameter_file_errors_name_every_field(machine, tmp_path):
    mod = params_module(machine)
    data = load_yaml(mod.PACKAGED_FILE)
    entries = [e for e in mod.SPEC if e.path and e.effect is None and e.default is not None
               and not e.integer]
    first, last = entries[0], entries[-1]
    data_bad = yaml.safe_load(yaml.safe_dump(data))
    sec, _, key = first.path.rpartition('.')
    (lookup(data_bad, sec) if sec else data_bad)[key] = 'abc'
    sec, _, key = last.path.rpartition('.')
    (lookup(data_bad, sec) if sec else data_bad)[key + '_typo'] = 1.0
    data_bad['effects'] = {'no_such_effect': {}}
    f = tmp_path / 'bad.yaml'
    f.write_text(yaml.safe_dump(data_bad))
    with pytest.raises(ParameterError) as err:
        mod.LOAD(f)
    msg = str(err.value)
    assert f"{f}: {first.path}: 'abc' is not a number" in msg
    assert f'{f}: {last.path}_typo: unknown key' in msg
    assert f'{f}: effects.no_such_effect: unknown effect' in msg


@pytest.mark.parametrize('machine', sorted(MACHINES))
def test_kernel_constants_are_the_specs_indices(machine):
    """Every upper-case int of the kernel module is a state-layout constant or is taken from
    the spec's index (``NAME = INDEX['field']``), and equals it; N_PARAMS is the vector's
    length; the compiled kernels carry the spec's layout."""
    mod = params_module(machine)
    kernels = importlib.import_module(MACHINES[machine]['kernels'])
    state_constants = MACHINES[machine]['states']
    named = {}                          # constant -> field, from the module's source
    for node in ast.parse(inspect.getsource(kernels)).body:
        if not isinstance(node, ast.Assign):
            continue
        targets = node.targets[0]
        names = targets.elts if isinstance(targets, ast.Tuple) else [targets]
        vals = node.value.elts if isinstance(node.value, ast.Tuple) else [node.value]
        for t, v in zip(names, vals):
            if (isinstance(t, ast.Name) and isinstance(v, ast.Subscript)
                    and isinstance(v.value, ast.Name) and v.value.id == 'INDEX'):
                assert isinstance(v.slice, ast.Constant), t.id
                named[t.id] = v.slice.value
    assert named, 'no index constant taken from INDEX'
    ints = {k: v for k, v in vars(kernels).items()
            if k.isupper() and isinstance(v, int) and not isinstance(v, bool)}
    loose = sorted(set(ints) - set(named) - state_constants - {'N_PARAMS', 'LAYOUT_KEY'})
    assert not loose, f'hand-numbered constants in {kernels.__name__}: {loose}'
    for const, fld in named.items():
        assert ints[const] == mod.SPEC.index[fld] == mod.INDEX[fld], const
    assert kernels.N_PARAMS == len(mod.SPEC.fields) == len(mod.VECTOR_FIELDS)
    assert kernels.LAYOUT_KEY == mod.SPEC.layout_key == kernels._layout_key()


@pytest.mark.parametrize('machine', sorted(MACHINES))
def test_identification_tables_come_from_the_spec(machine):
    from hydro_identification.models import ident_model
    model = ident_model(machine)
    oe, recal, groups = IDENT_TABLES[machine]
    spec = params_module(machine).SPEC
    assert model.oe_defaults == spec.identification_bounds() == oe
    assert list(model.oe_defaults) == list(oe)             # same order: same fits
    assert model.recalibration == spec.recalibration() == recal
    assert list(model.recalibration) == list(recal)
    assert spec.recalibration_groups() == groups
    # the diagnosis' candidates: each one alone and each group together
    cands = {c.name: c for c in model.candidates(params_module(machine).LOAD(None))
             if c.kind == 'recalibration'}
    assert set(cands) == set(recal) | set(groups)
    assert all(cands[g].fields == list(m) for g, m in groups.items())
    assert all(spec[n].identifiable for n in oe)


@pytest.mark.skipif(os.environ.get('NUMBA_DISABLE_JIT', '0') not in ('', '0'),
                    reason='no compilation, no cache')
def test_a_numba_cache_of_another_layout_is_dropped(tmp_path):
    """numba keeps compiled module-level ints in its cache and checks only the kernel's own
    source file: a constant taken from elsewhere survives a change there. The probe
    (paramspec.refresh_stale_numba_cache) notices and drops the stale compilation."""
    (tmp_path / 'kern.py').write_text(textwrap.dedent('''
        from pathlib import Path
        from numba import njit
        from hydro_plants.paramspec import refresh_stale_numba_cache
        KEY = int(Path(__file__).with_name('key.txt').read_text())
        @njit(cache=True)
        def _layout_key():
            return KEY
        @njit(cache=True)
        def constant():
            return KEY
        STALE = constant()          # before the probe: what the cache held
        REFRESHED = refresh_stale_numba_cache(globals(), _layout_key, KEY)
    '''))

    def run(key):
        (tmp_path / 'key.txt').write_text(str(key))
        out = subprocess.run([sys.executable, '-c', 'import kern; print(kern.STALE, '
                              'kern.REFRESHED, kern.constant.py_func(), kern._layout_key())'],
                             cwd=tmp_path, capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        return out.stdout.split()

    assert run(1) == ['1', 'False', '1', '1']
    assert run(2) == ['1', 'True', '2', '2']       # the stale cache is seen and dropped
    assert run(2) == ['2', 'False', '2', '2']      # compiled afresh for the new layout


def test_crane_rigid_body_is_all_or_nothing_and_presets_use_the_configuration_bounds():
    mod = params_module('forestry_crane')
    data = load_yaml(mod.PACKAGED_FILE)
    values, errors = mod.SPEC.read({**data, 'rigid_body': {'th1': 6.0e3}}, 'c.yaml')
    assert sorted(e for e in errors if 'rigid_body' in e) == [
        f'c.yaml: rigid_body.{k}: missing' for k in ('th2', 'th3', 'th4')]
    assert 'th1' not in mod.SPEC.read(data, 'c.yaml')[0]          # derived: not in the file
    calibrated = mod.CLS.from_dict(
        {**data, 'rigid_body': {'th1': 6.0e3, 'th2': 1.6e3, 'th3': 1.0e3, 'th4': 2.8e3}})
    assert calibrated.vector()[mod.INDEX['th4']] == 2.8e3
    assert mod.CLS.from_dict(calibrated.to_dict()) == calibrated
    bad = {**data, 'presets': {'perturbed': {'telescop': 0.7, 'telescope': 2, 'q3': 'x'}}}
    with pytest.raises(ParameterError) as err:
        mod.CLS.from_dict(bad, 'c.yaml')
    msg = str(err.value)
    assert 'c.yaml: presets.perturbed.telescop: unknown key; known: q3, telescope, payload' in msg
    assert 'c.yaml: presets.perturbed.telescope: 2.0 is above 1' in msg
    assert "c.yaml: presets.perturbed.q3: 'x' is not a number" in msg


def test_pneumatic_friction_entries_carry_the_orientation_factor_and_rig_keys_are_kept():
    mod = params_module('pneumatic_cylinder')
    p = mod.LOAD(preset='vertical_5.8kg')
    v = p.vector()
    for name in MACHINES['pneumatic_cylinder']['scaled']:
        assert v[mod.INDEX[name]] == p.vertical_scale * getattr(p, name)
    data = load_yaml(mod.PACKAGED_FILE)
    assert {'rig_effects', 'valve_command'} <= set(data)      # the adapter's, not refused
    assert mod.SPEC.read(data, 'p.yaml')[1] == []
    _, errors = mod.SPEC.read({**data, 'friction': {**data['friction'], 'statik': 80.0}},
                              'p.yaml')
    assert errors == ['p.yaml: friction.statik: unknown key; known: static, coulomb, viscous, '
                      'stick_velocity, stribeck_velocity, vertical_scale, test_to_test_std, '
                      'presliding_stiffness']
