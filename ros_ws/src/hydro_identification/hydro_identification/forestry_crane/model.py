"""The forestry crane boom (seed 000, La Hera & Ortiz Morales 2015) as identification sees it:
the identification model of its plug-in (entry point ``forestry_crane`` of
``hydro.identification_models``), with the paper's calibration procedure (Sect. 4.1,
:mod:`hydro_identification.forestry_crane.procedure`) as its ``procedure``."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import numpy as np

from hydro_plants.forestry_crane.params import SPEC as _SPEC

from hydro_identification.models import EffectsCandidatesMixin
from hydro_identification.simulators import WindowSimulator


class CraneIdentModel(EffectsCandidatesMixin):
    """The forestry crane boom (hydro_plants.forestry_crane) for identification."""

    name = 'forestry_crane'
    signals = ('position', 'chamber_a_pressure', 'chamber_b_pressure', 'command')
    outputs = ('position', 'chamber_a_pressure', 'chamber_b_pressure')
    units = {'position': 'rad', 'chamber_a_pressure': 'Pa', 'chamber_b_pressure': 'Pa',
             'command': '1'}
    # generic output-error defaults: name -> (low, high) as multiples of the nominal value
    # (the search ranges declared in the parameter spec)
    oe_defaults = _SPEC.identification_bounds()

    def load_params(self, path: str | Path | None):
        from hydro_plants.forestry_crane import load_crane_params
        return load_crane_params(path)

    def param_value(self, params, name: str) -> float:
        from hydro_plants.forestry_crane.params import INDEX
        return float(params.vector()[INDEX[name]])

    def with_values(self, params, values: dict[str, float]):
        rb = {k: v for k, v in values.items() if k in ('th1', 'th2', 'th3', 'th4')}
        other = {k: v for k, v in values.items() if k not in rb}
        if rb:
            th = dict(zip(('th1', 'th2', 'th3', 'th4'), params.theta))
            th.update(rb)
            other['rigid_body'] = th
        return params.replace(**other)

    def condition(self, uni, params, smoother: str = 'rts') -> dict[str, np.ndarray]:
        """q, q', q'' by the smoother; pA', pB' by Savitzky-Golay; states (N, 4)."""
        from hydro_identification.conditioning import derivatives
        h = uni.period
        v = uni.values
        res = 2 * math.pi / params.encoder_counts_per_rev
        # an incremental encoder reports the lower edge of its count: centre it
        q, qd, qdd = derivatives(v['position'] + 0.5 * res, h, method=smoother,
                                 resolution=res)
        pa, pa_dot, _ = derivatives(v['chamber_a_pressure'], h, method='savgol')
        pb, pb_dot, _ = derivatives(v['chamber_b_pressure'], h, method='savgol')
        u = np.clip(v['command'], -1.0, 1.0)
        states = np.column_stack([q, qd, v['chamber_a_pressure'], v['chamber_b_pressure']])
        return {'q': q, 'qd': qd, 'qdd': qdd, 'pa': v['chamber_a_pressure'], 'pa_dot': pa_dot,
                'pb': v['chamber_b_pressure'], 'pb_dot': pb_dot, 'u': u, 'states': states,
                'measured': {'position': q, 'chamber_a_pressure': v['chamber_a_pressure'],
                             'chamber_b_pressure': v['chamber_b_pressure']}}

    def simulator(self, params, cond: dict, period: float, window_s: float | None,
                  burn_in_s: float = 0.0):
        from hydro_plants.forestry_crane import kernels as K
        from hydro_plants.forestry_crane.params import INDEX
        # windows start from measurements [reading, q', pA, pB]: the kernel turns them into
        # full states with each candidate's own parameters (sensor bias, backlash, ...), and
        # the simulated position is the sensor's reading, as measured
        from hydro_plants.forestry_crane.effects import measured_position
        return WindowSimulator(
            K.simulate_batch, params.vector(), INDEX, cond['states'], cond['u'], period,
            params.substeps,
            {'position': measured_position, 'chamber_a_pressure': lambda s: s[..., 2],
             'chamber_b_pressure': lambda s: s[..., 3]}, window_s, burn_in_s=burn_in_s)

    # base parameters whose error no effect of the library represents (re-calibration):
    # name -> (unit, low, high multiples of the nominal value), from the parameter spec
    recalibration = _SPEC.recalibration()

    def procedure(self, params, cond, period, progress: Callable[[str], None]):
        from hydro_identification.forestry_crane.procedure import calibrate
        return calibrate(params, cond, period, progress=progress)


MODEL = CraneIdentModel()

__all__ = ['CraneIdentModel', 'MODEL']
