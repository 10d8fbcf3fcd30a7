"""The pressure-coupling drive as a plain model object (no ROS): reset, step, simulate.

See :mod:`hydro_plants.pressure_coupling_drive.kernels` for the equations (Ahn, Ho & Do 2011,
eqs. (1)-(11), (14)). States, inputs and parameter sets broadcast over a leading batch
dimension, so identification can simulate a population of candidate parameter sets or initial
conditions in one call.

Inputs (one value per control period, held over it): ``u`` the DCM voltage (V), ``pump`` the
P1 command (:data:`PUMP_AUTO` = -1: the on/off hysteresis of the paper's Sect. 4.2; 0 off;
1 on), ``brake`` the brake torque (N m, >= 0, opposing the rotation) and ``tau_ext`` an
external torque (N m along +w). Input checks at this boundary: a voltage beyond the command
range is clipped to it; a non-finite value of any input, a negative brake torque or a pump
command other than -1, 0, 1 is refused with a ValueError before the state is touched. (The
kernels themselves replace a non-finite input by the neutral one, as a last guard.)

Effects (:mod:`hydro_plants.pressure_coupling_drive.effects`) are entries of the parameter
vector; the ``dcm_delay`` dead time needs the commands of the past: :meth:`step` and
:meth:`step_one` keep a history of the DCM voltages (the first command held before the first
step after :meth:`reset`), :meth:`simulate` plays its own series.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from hydro_plants.paramfile import parameter_batch
from hydro_plants.pressure_coupling_drive import kernels as k
from hydro_plants.pressure_coupling_drive.effects import MAX_DELAY
from hydro_plants.pressure_coupling_drive.params import INDEX, VECTOR_FIELDS, DriveParams

STATE_NAMES = ('angle', 'speed', 'displacement_ratio', 'gas_volume', 'pump_on',
               'energy_pump', 'energy_drawn', 'energy_recovered', 'energy_relief')
OUTPUT_NAMES = ('speed', 'angle', 'shaft_torque', 'ideal_torque', 'hp_pressure',
                'lp_pressure', 'pump_flow', 'secondary_flow', 'relief_flow', 'pump_on',
                'displacement_ratio', 'stored_energy', 'energy_pump', 'energy_drawn',
                'energy_recovered', 'energy_relief')
PUMP_AUTO = k.PUMP_AUTO
PUMP_COMMANDS = (PUMP_AUTO, 0.0, 1.0)


def _series(value, batch: int, n: int, name: str) -> np.ndarray:
    """``value`` broadcast to (batch, n) float64, refused when not finite; with n = 1 a
    (batch,) value gives one value per batch member."""
    a = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError(f'{name}: not finite ({value!r})')
    if n == 1 and a.ndim == 1 and a.shape[0] == batch:
        a = a[:, None]
    try:
        return np.ascontiguousarray(np.broadcast_to(a, (batch, n)))
    except ValueError:
        raise ValueError(f'{name}: shape {a.shape} does not broadcast to ({batch}, {n})') \
            from None


class PressureCouplingDrive:
    """Secondary unit PM2 on an accumulator-fed HP line, driving a flywheel (seed 003).

    Parameters
    ----------
    params:
        One :class:`DriveParams`, a list of them (a batch), or a float array (B, N_PARAMS) in
        :data:`VECTOR_FIELDS` order.
    control_period:
        s; the inputs are held over each period (the paper samples at 2 ms).
    substeps:
        RK4 substeps per period (default: the parameter set's ``simulation.substeps``).
    """

    state_names = STATE_NAMES
    input_names = ('dcm_voltage', 'pump', 'brake', 'external_torque')
    output_names = OUTPUT_NAMES

    def __init__(self, params, control_period: float = 2e-3, substeps: Optional[int] = None):
        self.params, self.vector, self.substeps = parameter_batch(params, DriveParams,
                                                                  k.N_PARAMS, substeps)
        if not (math.isfinite(control_period) and control_period > 0):
            raise ValueError(f'control_period must be > 0 s, not {control_period!r}')
        if self.substeps < 1:
            raise ValueError(f'substeps must be >= 1, not {self.substeps}')
        self.control_period = float(control_period)
        self.states = np.zeros((self.batch, k.N_STATES))
        self.time = 0.0
        self._one = np.zeros(k.N_INPUTS)        # step_one's input buffer
        # the DCM command history of the dcm_delay effect (one voltage a period, newest
        # last), used only when some member has a dead time
        self._delayed = bool(np.any(self.vector[:, k.E_DELAY] > 0.0))
        cap = int(math.ceil(MAX_DELAY / self.control_period)) + 2
        self._ubuf = np.zeros((self.batch, cap))
        self._first = True

    @property
    def batch(self) -> int:
        return self.vector.shape[0]

    def param(self, name: str) -> np.ndarray:
        """Values of kernel parameter ``name`` across the batch."""
        return self.vector[:, INDEX[name]]

    # --- states -----------------------------------------------------------------------
    def initial_state(self, hp_pressure=None, speed=0.0, displacement_ratio=0.0,
                      pump_on=None) -> np.ndarray:
        """States (B, N_STATES): flywheel at ``speed`` (rad/s), angle 0, PM2 at
        ``displacement_ratio``, the accumulator at ``hp_pressure`` (Pa; default: the
        parameter file's initial pressure, else the precharge), P1 ``pump_on`` (0/1;
        default the file's), energy integrals 0."""
        b = self.batch
        if hp_pressure is None:
            hp_pressure = ([p.initial_hp_pressure for p in self.params] if self.params
                           else self.vector[:, k.P0])
        if pump_on is None:
            pump_on = [float(p.initial_pump_on) for p in self.params] if self.params else 0.0
        ps = _series(hp_pressure, b, 1, 'hp_pressure')[:, 0]
        out = np.zeros((b, k.N_STATES))
        out[:, k.W] = _series(speed, b, 1, 'speed')[:, 0]
        out[:, k.BETA] = np.clip(_series(displacement_ratio, b, 1, 'displacement_ratio')[:, 0],
                                 -1.0, 1.0)
        for i in range(b):
            p = self.vector[i]
            if not p[k.PR] <= ps[i]:
                raise ValueError(f'hp_pressure {ps[i]} Pa is below the LP line pressure')
            out[i, k.VGAS] = k.gas_volume_at(ps[i], p)
        out[:, k.PUMP] = (_series(pump_on, b, 1, 'pump_on')[:, 0] > 0.5).astype(np.float64)
        return out

    def reset(self, hp_pressure=None, speed=0.0, pump_on=None) -> np.ndarray:
        """Put the model at :meth:`initial_state` (PM2 at zero displacement) and time 0."""
        self.states = self.initial_state(hp_pressure, speed, 0.0, pump_on)
        self.time = 0.0
        self._first = True
        return self.states

    # --- integration ------------------------------------------------------------------
    def inputs(self, u, pump=PUMP_AUTO, brake=0.0, tau_ext=0.0, n: int = 1) -> np.ndarray:
        """The checked input array (B, n, N_INPUTS) of series broadcast to (B, n): u clipped
        to the command range; non-finite values, negative brake torques and pump commands
        other than -1, 0, 1 refused (ValueError)."""
        b = self.batch
        out = np.empty((b, n, k.N_INPUTS))
        umax = self.vector[:, k.UMAX][:, None]
        out[..., k.IN_U] = np.clip(_series(u, b, n, 'u'), -umax, umax)
        pp = _series(pump, b, n, 'pump')
        if not np.all(np.isin(pp, PUMP_COMMANDS)):
            raise ValueError(f'pump: commands are {PUMP_AUTO} (automatic), 0 (off), 1 (on)')
        out[..., k.IN_PUMP] = pp
        bb = _series(brake, b, n, 'brake')
        if np.any(bb < 0.0):
            raise ValueError('brake: the brake torque is a magnitude (>= 0 N m); a signed '
                             'torque goes to tau_ext')
        out[..., k.IN_BRAKE] = bb
        out[..., k.IN_TAU] = _series(tau_ext, b, n, 'tau_ext')
        return out

    def step(self, u, pump=PUMP_AUTO, brake=0.0, tau_ext=0.0) -> np.ndarray:
        """Advance every batch member by one control period with the inputs held (see
        :meth:`inputs` for the checks)."""
        inp = np.ascontiguousarray(self.inputs(u, pump, brake, tau_ext)[:, 0])
        if self._delayed:
            k.step_batch_history(self.states, inp, self.vector, self.control_period,
                                 self.substeps, self._ubuf, self._first)
            self._first = False
        else:
            k.step_batch(self.states, inp, self.vector, self.control_period, self.substeps)
        self.time += self.control_period
        return self.states

    def step_one(self, u: float, pump: float = PUMP_AUTO, brake: float = 0.0,
                 tau_ext: float = 0.0, dt: float | None = None) -> None:
        """:meth:`step` for batch member 0 with plain floats (a plant node's hot path); the
        same checks. ``dt``: integrate this time instead of one period (same substep size)."""
        inp = self._one
        for name, v in (('u', u), ('pump', pump), ('brake', brake), ('tau_ext', tau_ext)):
            if not math.isfinite(v):
                raise ValueError(f'{name}: not finite ({v!r})')
        if pump not in PUMP_COMMANDS:
            raise ValueError(f'pump: commands are {PUMP_AUTO} (automatic), 0 (off), 1 (on)')
        if brake < 0.0:
            raise ValueError('brake: the brake torque is a magnitude (>= 0 N m)')
        umax = self.vector[0, k.UMAX]
        inp[k.IN_U] = -umax if u < -umax else (umax if u > umax else u)
        inp[k.IN_PUMP], inp[k.IN_BRAKE], inp[k.IN_TAU] = pump, brake, tau_ext
        period = self.control_period if dt is None else dt
        nsub = self.substeps if period == self.control_period else max(
            1, int(math.ceil(self.substeps * dt / self.control_period)))
        if self._delayed:
            ubuf = self._ubuf[0]
            k.push_command(ubuf, inp[k.IN_U], self.vector[0], self._first)
            self._first = False
            k.rk4_period_history(self.states[0], inp, self.vector[0], period, nsub, ubuf,
                                 ubuf.shape[0] - 1)
        else:
            k.rk4_period(self.states[0], inp, self.vector[0], period, nsub)
        self.time += period

    def simulate(self, u, pump=PUMP_AUTO, brake=0.0, tau_ext=0.0, x0=None) -> np.ndarray:
        """Simulate from input series, one value per control period: ``u`` (N,) or (B, N)
        (sets N), the others scalars or series broadcast to (B, N). ``x0``: (B, N_STATES) or
        (N_STATES,) (default: :meth:`reset`). Returns states (B, N + 1, N_STATES); the
        model's state is left at the last one."""
        u = np.asarray(u, dtype=np.float64)
        n = u.shape[-1]
        inp = np.ascontiguousarray(self.inputs(u, pump, brake, tau_ext, n))
        x = self.reset() if x0 is None else np.array(np.broadcast_to(
            np.asarray(x0, dtype=np.float64), (self.batch, k.N_STATES)))
        out = k.simulate_inputs(np.ascontiguousarray(x), inp, self.vector,
                                self.control_period, self.substeps)
        self.states = np.ascontiguousarray(out[:, -1])
        self.time += n * self.control_period
        return out

    # --- outputs ----------------------------------------------------------------------
    def outputs(self, states=None) -> dict[str, np.ndarray]:
        """The outputs (:data:`OUTPUT_NAMES`) of states (B, N_STATES) or (B, N, N_STATES),
        each of shape (B,) or (B, N): speed (rad/s), angle (rad), shaft torque Ta and ideal
        torque Ti (N m), ps and pr (Pa), q1, q2 and the relief flow (m^3/s), pump state,
        beta, the accumulator's stored energy and the energy integrals (J)."""
        s = self.states if states is None else np.asarray(states, dtype=np.float64)
        s3 = np.ascontiguousarray(s[:, None, :] if s.ndim == 2 else s)
        out = k.outputs_batch(s3, self.vector)
        if s.ndim == 2:
            out = out[:, 0]
        return {name: out[..., i] for i, name in enumerate(OUTPUT_NAMES)}

    def stiffness(self, brake: float = 0.0) -> dict[str, float]:
        """The fastest rates (1/s) of the right-hand side's linearisation, batch member 0: the
        smoothed torques opposing the motion at w = 0 (friction at Ts, T0, Cf |Ti| at the
        relief pressure, a brake of ``brake`` N m) over w_eps J; the relief valve's slope on
        the gas compliance at the relief pressure, Kr n p / V; the DCM 1/tau; the
        accumulator-flywheel oscillation at beta = 1 and the relief pressure. The substep h
        is stable for h max(rate) < 2.78 (RK4 on the real axis)."""
        p = self.vector[0]
        ti_max = p[k.DMAX] * (p[k.PRELIEF] - p[k.PR])
        coulomb = p[k.TS] + p[k.T0] + p[k.CF] * ti_max + brake
        v_rel = k.gas_volume_at(p[k.PRELIEF], p)
        comp = p[k.NPOLY] * p[k.PRELIEF] / v_rel
        return {'friction_at_rest': coulomb / (p[k.WEPS] * p[k.J]),
                'relief': p[k.KRELIEF] * comp,
                'dcm': 1.0 / p[k.TAU],
                'hydraulic_oscillation': p[k.DMAX] * math.sqrt(comp / p[k.J])}


def gas_energy_change(model: PressureCouplingDrive, states: np.ndarray) -> np.ndarray:
    """The accumulator's stored energy along states (B, N, N_STATES) minus its first value
    (J): what the energy integrals must balance, E_pump + E_recovered - E_drawn - E_relief."""
    e = model.outputs(states)['stored_energy']
    return e - e[:, :1]


__all__ = ['OUTPUT_NAMES', 'PUMP_AUTO', 'PressureCouplingDrive', 'STATE_NAMES',
           'VECTOR_FIELDS', 'gas_energy_change']
