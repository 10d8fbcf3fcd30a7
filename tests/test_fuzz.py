"""Property-based fuzzing (hypothesis) of the readers of outside data: the CDR decoders of the
nodes' hot paths, the topic-map reader, the parameter-file readers of every machine and the
recording reader. Whatever the bytes or the YAML, each gives a result or its documented
error (a one-line message a command line prints), never another exception.
"""
from __future__ import annotations

import math
import struct
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydro_msgs_py import cdr

FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])
DECODERS = [cdr.decode_joint_state, cdr.decode_fluid_pressure, cdr.decode_joint_trajectory,
            cdr.decode_clock]

names = st.text(st.characters(codec='utf-8', exclude_categories=('Cs',)), max_size=12)
floats = st.floats(allow_nan=True, allow_infinity=True)
stamps = st.integers(0, (2**31 - 1) * 10**9)   # builtin_interfaces/Time: int32 seconds


def _cdr_prefix() -> st.SearchStrategy[bytes]:
    """Bytes that start like a CDR message (little- or big-endian encapsulation header), so
    the decoders get past the header and meet damage in the body."""
    return st.builds(lambda head, body: head + body,
                     st.sampled_from([b'\x00\x01\x00\x00', b'\x00\x00\x00\x00',
                                      b'\x00\x03\x00\x00']),
                     st.binary(max_size=256))


@pytest.mark.parametrize('decode', DECODERS, ids=lambda f: f.__name__)
@FUZZ
@given(data=st.one_of(st.binary(max_size=300), _cdr_prefix()))
def test_cdr_decoders_answer_or_raise_cdr_error(decode, data):
    try:
        decode(data)
    except cdr.CdrError:
        pass


@FUZZ
@given(frame=names, joints=st.lists(names, max_size=6), stamp=stamps, data=st.data())
def test_joint_state_round_trips_any_values(frame, joints, stamp, data):
    n = len(joints)
    pos = data.draw(st.lists(floats, min_size=n, max_size=n))
    vel = data.draw(st.lists(floats, max_size=n))
    eff = data.draw(st.lists(floats, max_size=n))
    buf = cdr.JointStateEncoder(frame, joints).encode(stamp, pos, vel, eff)
    out = cdr.decode_joint_state(buf)
    assert out.stamp_ns == stamp and out.frame_id == frame and out.name == joints
    for a, b in ((out.position, pos), (out.velocity, vel), (out.effort, eff)):
        assert len(a) == len(b)
        assert all((math.isnan(x) and math.isnan(y)) or x == y for x, y in zip(a, b))
    # and every truncation of it is a clean error or a (shorter-field) answer, never a crash
    for cut in range(0, len(buf), max(1, len(buf) // 16)):
        try:
            cdr.decode_joint_state(buf[:cut])
        except cdr.CdrError:
            pass


@FUZZ
@given(frame=names, stamp=stamps, p=floats)
def test_fluid_pressure_round_trips(frame, stamp, p):
    out = cdr.decode_fluid_pressure(cdr.FluidPressureEncoder(frame).encode(stamp, p))
    assert out.stamp_ns == stamp and out.frame_id == frame
    assert (math.isnan(p) and math.isnan(out.fluid_pressure)) or out.fluid_pressure == p


# --- YAML-shaped input -------------------------------------------------------------------
scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12), floats,
                    st.text(max_size=20))
yaml_values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=12), inner, max_size=4)),
    max_leaves=20)


@FUZZ
@given(data=yaml_values)
def test_topic_map_reader_answers_or_raises_map_error(data):
    from hydro_identification.errors import MapError
    from hydro_identification.signals import TopicMap
    try:
        TopicMap.from_dict(data)
    except MapError as exc:
        assert str(exc)


def _machine_params():
    from hydro_msgs_py import plugins
    from hydro_plants.forestry_crane.params import load_crane_params
    from hydro_plants.pneumatic_cylinder.params import load_pneumatic_params
    from hydro_plants.pressure_coupling_drive.params import load_drive_params
    loaders = {'forestry_crane': load_crane_params, 'pneumatic_cylinder': load_pneumatic_params,
               'pressure_coupling_drive': load_drive_params}
    return [(name, load, yaml.safe_load(plugins.machine(name).packaged_params_file()
                                        .read_text())) for name, load in loaders.items()]


MACHINE_PARAMS = _machine_params()


def _paths(d, prefix=()):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _paths(v, (*prefix, k))
    else:
        yield prefix


def _load_text(load, tmp_path: Path, text: str):
    import uuid
    path = tmp_path / f'{uuid.uuid4().hex}.yaml'
    path.write_text(text)
    return load(path)


@pytest.mark.parametrize('name,load,good', MACHINE_PARAMS, ids=[m[0] for m in MACHINE_PARAMS])
@FUZZ
@given(data=st.data())
def test_parameter_files_load_or_raise_parameter_error(name, load, good, data, tmp_path):
    """The packaged file with entries replaced by anything YAML can hold, or removed: a
    parameter set, or a ParameterError (one message naming the entries)."""
    import copy
    from hydro_plants.paramfile import ParameterError
    d = copy.deepcopy(good)
    paths = list(_paths(d))
    for _ in range(data.draw(st.integers(1, 4))):
        path = data.draw(st.sampled_from(paths))
        node = d
        for k in path[:-1]:
            if not isinstance(node, dict) or k not in node:
                break
            node = node[k]
        else:
            if isinstance(node, dict):
                if data.draw(st.booleans()):
                    node[path[-1]] = data.draw(yaml_values)
                else:
                    node.pop(path[-1], None)
    try:
        _load_text(load, tmp_path, yaml.safe_dump(d))
    except ParameterError as exc:
        assert str(exc)


@pytest.mark.parametrize('name,load,good', MACHINE_PARAMS, ids=[m[0] for m in MACHINE_PARAMS])
@FUZZ
@given(data=st.one_of(yaml_values.map(yaml.safe_dump), st.text(max_size=200)))
def test_parameter_files_of_any_shape_or_text_raise_parameter_error(name, load, good, data,
                                                                    tmp_path):
    from hydro_plants.paramfile import ParameterError
    try:
        _load_text(load, tmp_path, data)
    except ParameterError as exc:
        assert str(exc)


# --- recordings --------------------------------------------------------------------------
@pytest.fixture(scope='module')
def small_recording(tmp_path_factory) -> Path:
    """A small valid rosbag2 recording written with the project's writer."""
    from hydro_recording.recorder_node import Rosbag2McapWriter
    d = tmp_path_factory.mktemp('rec') / 'bag'
    w = Rosbag2McapWriter(d, chunk_size=512)
    cid = w.add_topic('/crane/joint_states', 'sensor_msgs/msg/JointState',
                      offered_qos_profiles=[])
    enc = cdr.JointStateEncoder('', ['boom'])
    for k in range(60):
        w.write(cid, k * 1_000_000, enc.encode(k * 1_000_000, [0.1 * k], [0.0], [0.0]))
    w.close()
    return d


def _read_everything(bag: Path) -> int:
    from hydro_recording.bag import open_recording
    rec = open_recording(bag)
    n = 0
    for topic in rec.topics:
        for _ in rec.messages(topic):
            n += 1
    return n


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(0, 10**6), flips=st.lists(st.tuples(st.integers(0, 10**6),
                                                           st.integers(0, 255)), max_size=4),
       meta=st.sampled_from(['keep', 'drop', 'garbage', 'yaml_list']))
def test_recording_reader_reads_or_raises_recording_error(small_recording, tmp_path, cut,
                                                           flips, meta):
    """A recording truncated anywhere, with bytes changed anywhere, with its metadata.yaml
    kept, missing, garbage or the wrong shape: read what is readable, or a RecordingError."""
    import shutil
    import uuid
    import warnings
    from hydro_recording.errors import RecordingError
    d = tmp_path / uuid.uuid4().hex / 'bag'
    shutil.copytree(small_recording, d)
    mcap_file = next(d.glob('*.mcap'))
    raw = bytearray(mcap_file.read_bytes())
    raw = raw[:cut % (len(raw) + 1)]
    for at, value in flips:
        if raw:
            raw[at % len(raw)] = value
    mcap_file.write_bytes(bytes(raw))
    if meta == 'drop':
        (d / 'metadata.yaml').unlink()
    elif meta == 'garbage':
        (d / 'metadata.yaml').write_bytes(struct.pack('8d', *range(8)))
    elif meta == 'yaml_list':
        (d / 'metadata.yaml').write_text('- 1\n- 2\n')
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        try:
            _read_everything(d)
        except RecordingError as exc:
            assert str(exc)
