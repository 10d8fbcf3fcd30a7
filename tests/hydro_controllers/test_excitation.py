"""The identification experiment per command channel: one channel as before; several, each
pulled towards its own joint, with settings of its own from the file's ``channels``."""
from __future__ import annotations

import pytest

from hydro_controllers.excitation import make_experiment
from hydro_msgs_py.domain import Measurement, Reference

REF = Reference(0, [0.0], [0.0], [0.0], [0.0])


def meas(*q):
    return Measurement(stamp_ns=0, position=list(q))


def test_one_channel_is_the_single_law():
    law = make_experiment('excitation')
    law.use_channels(('boom_valve',))
    assert law.update(1.3, meas(0.2), REF) == [law.command(1.3, 0.2)]


def test_several_channels_each_pull_towards_their_joint(tmp_path):
    f = tmp_path / 'x.yaml'
    f.write_text('kp: 2.0\ncentre: 0.1\nsweep: 0.0\n'
                 'schedule: [{amplitude: 0.2, frequency: 1.0, duration: 4.0}]\n'
                 'channels:\n  left_valve: {joint: 1}\n'
                 '  right_valve: {joint: 0, offset: 0.05, schedule: '
                 '[{amplitude: 0.1, frequency: 2.0, duration: 4.0}]}\n')
    law = make_experiment('excitation', str(f))
    law.use_channels(('left_valve', 'right_valve'))
    u = law.update(0.3, meas(0.15, 0.05), REF)
    left, right = law.per_channel['left_valve'][0], law.per_channel['right_valve'][0]
    assert u == [left.command(0.3, 0.05), right.command(0.3, 0.15)]
    assert u[0] != u[1] and right.offset == 0.05 and left.kp == 2.0
    # without a channels section: the same settings, channel k pulled towards joint k
    plain = make_experiment('excitation')
    plain.use_channels(('a', 'b'))
    assert plain.update(0.3, meas(0.15, 0.05), REF) == [plain.command(0.3, 0.15),
                                                        plain.command(0.3, 0.05)]


@pytest.mark.parametrize('text, what', [('channels: [a]\n', 'channels must map'),
                                        ('channels: {a: {joint: -1}}\n', 'joint must be'),
                                        ('channels: {a: {bogus: 1}}\n', 'unknown keys')])
def test_bad_channel_settings_are_named(tmp_path, text, what):
    f = tmp_path / 'bad.yaml'
    f.write_text(text)
    with pytest.raises(ValueError, match=what):
        make_experiment('excitation', str(f))
