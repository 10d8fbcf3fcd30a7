"""The pneumatic rodless cylinder (seed 001, Ning & Bone 2007) as identification sees it: the
identification model of its plug-in (entry point ``pneumatic_cylinder`` of
``hydro.identification_models``); the generic output-error estimator calibrates it."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hydro_plants.pneumatic_cylinder.params import SPEC as _SPEC

from hydro_identification.models import EffectsCandidatesMixin
from hydro_identification.simulators import WindowSimulator


class PneumaticIdentModel(EffectsCandidatesMixin):
    """The pneumatic rodless cylinder (hydro_plants.pneumatic_cylinder, seed 001).

    Parameter names are those of the kernel's flat vector (``params.VECTOR_FIELDS``):
    ``static_friction``, ``coulomb_friction``, ``viscous_friction`` (Fsf, Fcf, Cvf of eq. (6),
    in the parameter set's orientation), ``max_conductance`` (Cmax, the valve's flow capacity)
    and ``underlap`` (xi0) of (B8)-(B9), ... and the effect fields (``stribeck_friction.peak``).
    Windows start from the measured state: the encoder position (centred on its count), the
    smoothed velocity, both measured chamber pressures and the spool state that the recorded
    commands give through the first-order spool lag.
    """

    name = 'pneumatic_cylinder'
    signals = ('position', 'chamber_a_pressure', 'chamber_b_pressure', 'command')
    outputs = ('position', 'chamber_a_pressure', 'chamber_b_pressure')
    units = {'position': 'm', 'chamber_a_pressure': 'Pa', 'chamber_b_pressure': 'Pa',
             'command': 'V'}
    # output-error defaults: the friction of eq. (6) and the valve's capacity and underlap,
    # name -> (low, high) multiples of the nominal value (the parameter spec's search ranges)
    oe_defaults = _SPEC.identification_bounds()
    # base parameters whose error no effect of the library represents (re-calibration):
    # name -> (unit, low, high multiples of the nominal value), from the parameter spec
    recalibration = _SPEC.recalibration()
    # friction entries of the vector are the file's values times the orientation / run factor
    start_smoothing_s = 0.05
    _friction = {'static_friction': 'static_friction', 'coulomb_friction': 'coulomb_friction',
                 'viscous_friction': 'viscous_friction'}

    def load_params(self, path: str | Path | None):
        from hydro_plants.pneumatic_cylinder import load_pneumatic_params
        return load_pneumatic_params(path)

    def param_value(self, params, name: str) -> float:
        from hydro_plants.pneumatic_cylinder.params import INDEX
        return float(params.vector()[INDEX[name]])

    def with_values(self, params, values: dict[str, float]):
        """A parameter set with these vector entries (what a fit estimated); the friction
        entries are divided by the orientation / run factor they carry in the vector."""
        from hydro_plants.paramfile import ParameterError
        from hydro_plants.pneumatic_cylinder.params import INDEX
        changes: dict[str, float] = {}
        for name, v in values.items():
            if name not in INDEX:
                raise KeyError(f'model {self.name} has no parameter {name!r}')
            if name in self._friction:
                changes[self._friction[name]] = float(v) / params.friction_scale
            elif name == 'spool_rate':
                changes['spool_bandwidth'] = float(v) / (2.0 * math.pi)
            elif name == 'supply_pressure':
                changes['supply_gauge'] = float(v) - params.atmosphere
            elif name == 'moving_mass':
                changes['carriage_mass'] = float(v) - params.configuration.payload
            elif '.' in name or hasattr(params, name) and not isinstance(
                    getattr(type(params), name, None), property):
                changes[name] = float(v)
            else:
                raise ParameterError(f'{name} is derived from other parameters and cannot be '
                                     'written to a parameter file; estimate those instead')
        return params.replace(**changes)

    def condition(self, uni, params, smoother: str = 'rts') -> dict[str, np.ndarray]:
        """y, y', y'' by the smoother from the encoder; pa, pb as measured; u in V."""
        from hydro_identification.conditioning import derivatives
        h = uni.period
        v = uni.values
        res = params.encoder_resolution
        # the encoder floors the position to its count: centre it
        q, qd, qdd = derivatives(v['position'] + 0.5 * res, h, method=smoother,
                                 resolution=res)
        pa, pb = v['chamber_a_pressure'], v['chamber_b_pressure']
        # window starts from smoothed pressures (cubic Savitzky-Golay over 50 ms, a third of
        # the sensor noise): near the valve's null the chambers forget a start error only over
        # ~1 s (the flow-pressure gain of the open-centre valve is small), so raw noisy starts
        # would leave a pressure offset in each window that a parameter could fit
        pa_s, pa_dot, _ = derivatives(pa, h, method='savgol', window_s=self.start_smoothing_s)
        pb_s, pb_dot, _ = derivatives(pb, h, method='savgol', window_s=self.start_smoothing_s)
        umax = params.command_range
        u = np.clip(v['command'], -umax, umax)
        states = np.column_stack([q, qd, pa_s, pb_s])
        return {'q': q, 'qd': qd, 'qdd': qdd, 'pa': pa, 'pa_dot': pa_dot, 'pb': pb,
                'pb_dot': pb_dot, 'u': u, 'states': states,
                'measured': {'position': q, 'chamber_a_pressure': pa, 'chamber_b_pressure': pb}}

    @staticmethod
    def spool_states(u: np.ndarray, rate: float, period: float) -> np.ndarray:
        """The spool position (V) at the start of every period from the commands: the exact
        zero-order-hold solution of the first-order lag spool' = w (u - spool), w = ``rate``,
        starting at rest at the first command; the command itself when w = 0."""
        u = np.asarray(u, dtype=float)
        if rate <= 0.0:
            return u.copy()
        a = math.exp(-rate * period)
        s = np.empty_like(u)
        s[0] = u[0]
        for k in range(1, len(u)):
            s[k] = u[k - 1] + (s[k - 1] - u[k - 1]) * a
        return s

    def simulator(self, params, cond: dict, period: float, window_s: float | None,
                  burn_in_s: float = 0.0):
        from hydro_plants.pneumatic_cylinder import kernels as K
        from hydro_plants.pneumatic_cylinder.params import INDEX
        spool = self.spool_states(cond['u'], params.spool_rate, period)
        states = np.column_stack([cond['states'][:, :4], spool])
        return WindowSimulator(
            K.simulate_batch, params.vector(), INDEX, states, cond['u'], period,
            params.substeps,
            {'position': lambda s: s[..., 0], 'chamber_a_pressure': lambda s: s[..., 2],
             'chamber_b_pressure': lambda s: s[..., 3]}, window_s, burn_in_s=burn_in_s)


MODEL = PneumaticIdentModel()

__all__ = ['MODEL', 'PneumaticIdentModel']
