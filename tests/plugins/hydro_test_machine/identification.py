"""The test cylinder as ``hydro-identify`` sees it (a test fixture, not a model from the
literature): the object the ``hydro.identification_models`` entry point ``test_cylinder``
names (:data:`MODEL`).

Recorded signals (names of :func:`hydro_identification.signals.default_map`, made from the
machine's interface): ``position`` (encoder, m), ``chamber_pressure`` (Pa gauge) and
``command``. Windows of the output-error simulation start from the measured state: the
encoder position centred on its count and smoothed (Kalman RTS), its velocity, and the
chamber pressure smoothed over 50 ms (a tenth of the transducer noise).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from hydro_identification.models import EffectsCandidatesMixin
from hydro_identification.simulators import WindowSimulator


class CylinderIdentModel(EffectsCandidatesMixin):
    """The test cylinder (:mod:`hydro_test_machine`) for identification and diagnosis.

    Parameter names are those of the kernel's flat vector (:data:`hydro_test_machine.params.
    FIELDS`): the spec names (``valve_gain``, ``viscous_friction``, ...) and the effect field
    ``coulomb_friction.force``.
    """

    name = 'test_cylinder'
    signals = ('position', 'chamber_pressure', 'command')
    outputs = ('position', 'chamber_pressure')
    units = {'position': 'm', 'chamber_pressure': 'Pa', 'command': '1'}
    # output-error defaults: name -> (low, high) as multiples of the nominal value
    oe_defaults = {'valve_gain': (0.5, 2.0), 'viscous_friction': (0.3, 3.0)}
    # base parameters whose error no effect of the catalogue represents (re-calibration)
    recalibration = {'valve_gain': ('m^3/(s sqrt(Pa))', 0.6, 1.5),
                     'viscous_friction': ('N s/m', 0.5, 2.0)}
    start_smoothing_s = 0.05
    smoother_bandwidth_hz = 10.0

    def load_params(self, path: str | Path | None):
        from hydro_test_machine.params import load_params
        return load_params(path)

    def param_value(self, params, name: str) -> float:
        from hydro_test_machine.params import INDEX
        if name not in INDEX:
            raise KeyError(f'model {self.name} has no parameter {name!r}')
        return float(params.vector()[INDEX[name]])

    def with_values(self, params, values: dict[str, float]):
        """A parameter set with these vector entries (what a fit estimated)."""
        from hydro_test_machine.params import INDEX
        for name in values:
            if name not in INDEX:
                raise KeyError(f'model {self.name} has no parameter {name!r}')
        return params.replace(**{k: float(v) for k, v in values.items()})

    def condition(self, uni, params, smoother: str = 'rts') -> dict:
        """x, x', x'' by the smoother from the encoder; p as measured (and smoothed for the
        window starts); u clipped to [-1, 1]; the measured outputs."""
        from hydro_identification.conditioning import derivatives
        h = uni.period
        v = uni.values
        res = params.encoder_resolution
        opts = {'resolution': res, 'bandwidth_hz': self.smoother_bandwidth_hz} \
            if smoother == 'rts' else {}
        # the encoder floors the position to its count: centre it
        x, xd, xdd = derivatives(np.asarray(v['position']) + 0.5 * res, h, method=smoother,
                                 **opts)
        p = np.asarray(v['chamber_pressure'], dtype=float)
        p_s, p_dot, _ = derivatives(p, h, method='savgol', window_s=self.start_smoothing_s)
        u = np.clip(np.asarray(v['command'], dtype=float), -1.0, 1.0)
        states = np.column_stack([x, xd, p_s])
        return {'q': x, 'qd': xd, 'qdd': xdd, 'p': p, 'p_dot': p_dot, 'u': u,
                'states': states, 'measured': {'position': x, 'chamber_pressure': p}}

    def simulator(self, params, cond: dict, period: float, window_s: float | None,
                  burn_in_s: float = 0.0) -> WindowSimulator:
        from hydro_test_machine import model as K
        from hydro_test_machine.params import INDEX
        return WindowSimulator(
            K.simulate_batch, params.vector(), INDEX, cond['states'], cond['u'], period,
            params.substeps,
            {'position': lambda s: s[..., 0], 'chamber_pressure': lambda s: s[..., 2]},
            window_s, burn_in_s=burn_in_s)


MODEL = CylinderIdentModel()

__all__ = ['CylinderIdentModel', 'MODEL']
