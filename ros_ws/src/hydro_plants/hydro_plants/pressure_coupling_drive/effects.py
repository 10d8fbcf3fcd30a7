"""The effects library of the pressure-coupling drive (:mod:`hydro_plants.effects` for what an
effect is).

Where the terms enter the model of :mod:`hydro_plants.pressure_coupling_drive.kernels` (Ahn,
Ho & Do, "Investigation of speed control of a pressure coupling energy saving hydraulic
system", FPM 2011, seed 003, eqs. (1)-(11), (14); state ``[theta, w, beta, V_gas, pump, ...]``),
extra amounts added to the base entries of the flat vector:

* flywheel friction, eq. (10): ``coulomb_friction`` (+Tc, and Ts with it: the level at every
  speed), ``stribeck_friction`` (+Ts, the break-away level), ``viscous_friction`` (+C);
* the secondary unit PM2, eqs. (3)-(6): ``volumetric_leakage`` (+Cs), ``torque_loss`` (+T0);
* the displacement control mechanism, eqs. (7), (14): ``dcm_deadzone`` (bp + w, bn - w),
  ``dcm_delay`` (a dead time of the DCM voltage ahead of the dead-zone);
* the HP accumulator, eq. (8): ``accumulator_precharge`` (p0 (1 + change));
* the brake, eq. (11): ``brake_torque_offset`` (the reducing-valve brake's torque is
  (1 + gain) T_cmd + offset, floored at 0, while it is commanded);
* the transducers, measurement only (:class:`~hydro_plants.pressure_coupling_drive.sensors.
  DriveSensors`; the states are untouched): ``sensor_bias`` (zero offsets of the speed
  sensor, the torque sensor and the HP pressure transducer).

Every effect that is exactly a change of a base entry says so in ``same_as`` (the diagnosis
then offers that re-calibration): the friction, loss, leakage and dead-zone terms add to the
base entry wherever the kernel uses it. The precharge is the one that is the same as a base
parameter of another unit: while the gas volume is below V0 (the accumulator not empty, the
paper's model), ps(V) = p0 (V0 / V)^n, and ps' = n ps^(1 + 1/n) q / (V0 p0^(1/n)) depends on p0
and V0 only through V0 p0^(1/n); a precharge p0 (1 + c) gives exactly the pressures of a gas
volume V0 (1 + c)^(1/n). With the HP pressure measured and the pressure not in the emptied
branch the two are one change, so ``accumulator_precharge`` is ``same_as`` the gas volume.

Resolutions (the smallest departure that matters on this bench) against what it resolves: the
speed sensor's 12-bit A/D step over +-3000 rpm (0.153 rad/s) with 0.05 rad/s noise, the torque
sensor's 0.098 N m step with 0.2 N m noise, the HP transducer's 0.061 bar step with 0.2 bar
noise, the D/A's 4.9 mV step over +-10 V; the flywheel J = 2.5 kg m^2 turns a torque of dT
over t seconds into a speed change dT t / J.

Sources besides the paper: Olsson et al. (1998) and Armstrong-Helouvry et al. (1994)
(friction); Tao & Kokotovic (1994, 1996) (dead-zone); Normey-Rico & Camacho (2007) (dead
time); J. Ivantysyn & M. Ivantysynova, *Hydrostatic Pumps and Motors*, Akademia Books 2001
(loss structure of axial-piston units: laminar leakage, constant and load-dependent torque
losses); J. Fraden, *Handbook of Modern Sensors*, Springer 2016 (a transducer's offset); H. E.
Merritt, *Hydraulic Control Systems*, Wiley 1967 (gas accumulators).
"""
from __future__ import annotations

from hydro_plants.effects import Effect, effect_parameter


def _p(effect: str, name: str, unit: str, neutral: float, bounds: tuple[float, float],
       typical: float, doc: str, resolution: float = 0.0):
    """An effect parameter whose description carries the source tag of the parameter file
    ([A]: an effect is an assumed departure from the paper's model, off by default)."""
    return effect_parameter(effect, name, unit, neutral, bounds, typical,
                            f'{doc} [A: effects catalogue, neutral = the paper\'s model]',
                            resolution)

#: the largest DCM dead time of the catalogue (s); the model objects' command history covers it
MAX_DELAY = 0.1

EFFECTS: tuple[Effect, ...] = (
    Effect(
        'coulomb_friction', 'flywheel (bearings and seals of the flywheel shaft)',
        (_p('coulomb_friction', 'torque', 'N m', 0.0, (0.0, 20.0), 2.0,
            'extra Coulomb friction torque of the flywheel, opposing the rotation',
            # 0.05 N m over a 10 s coast-down changes the speed by 0.2 rad/s, about one
            # A/D step of the speed sensor
            resolution=0.05),),
        'Coulomb friction: Tc + dTc and Ts + dTc in eq. (10) of Ahn et al. 2011 (Tfr = [Tc + '
        '(Ts - Tc) exp(-|w|/a)] sgn w + C w): the friction level rises at every speed, the '
        'break-away included (worn seals or bearings; a Coulomb level above the static one '
        'is no friction curve a parameter file accepts). Olsson et al. (1998). Exactly a '
        'change of the base entries coulomb and static_friction (same_as).',
        'a constant torque deficit opposing the rotation: the flywheel accelerates less and '
        'coasts down faster than the model by dTc / J, at every speed, and breaks away later; '
        'the shaft torque (PM2 side) is as in the model for the same displacement and '
        'pressure.',
        same_as=('coulomb', 'static_friction')),
    Effect(
        'stribeck_friction', 'flywheel (break-away friction of the shaft at rest)',
        (_p('stribeck_friction', 'peak', 'N m', 0.0, (0.0, 10.0), 2.5,
            'extra static (break-away) friction torque above the present Ts',
            # 0.1 N m: held for the 0.5 s of a slow torque ramp through break-away it is
            # 0.02 rad/s of speed, the noise of the speed sensor
            resolution=0.1),),
        'Stribeck friction: Ts + dTs in eq. (10) of Ahn et al. 2011, the level that decays to '
        'Tc over the Stribeck speed a. Armstrong-Helouvry et al. (1994). Exactly a change of '
        'the base entry static_friction (same_as).',
        'only near zero speed (|w| below a few a = 0.05 rad/s, under the speed sensor\'s A/D '
        'step): a flywheel at rest breaks away later on a slow torque ramp (the identification '
        'schedule\'s break-away segments) and stops earlier at the end of a coast-down; '
        'nothing at speed. A rise of 2.5 N m halves the speed gap of a 46 s cut of the '
        'packaged schedule; over the whole 61 s schedule it lowers it 1.87 times and one of '
        '1.5 N m by a fifth: strong evidence, below the practical threshold, not reported.',
        same_as=('static_friction',)),
    Effect(
        'viscous_friction', 'flywheel (bearings and windage)',
        (_p('viscous_friction', 'coefficient', 'N m s/rad', 0.0, (0.0, 0.5), 0.05,
            'extra viscous friction coefficient of the flywheel',
            # 5e-4 N m s/rad is 0.05 N m at 100 rad/s (the Coulomb resolution)
            resolution=5.0e-4),),
        'Viscous friction: C + dC in eqs. (10), (12) of Ahn et al. 2011. Olsson et al. '
        '(1998). Exactly a change of the base entry viscous (same_as).',
        'a torque deficit proportional to the speed: lower steady speeds for the same '
        'displacement (most at high speed), a coast-down decaying faster the faster it runs.',
        same_as=('viscous',)),
    Effect(
        'dcm_deadzone', 'displacement control mechanism of PM2 (voltage input)',
        (_p('dcm_deadzone', 'width', 'V', 0.0, (0.0, 1.0), 0.2,
            'extra half-width of the dead-zone on both sides: bp + width, bn - width',
            # 5 mV is the D/A's step (12 bit over +-10 V)
            resolution=5.0e-3),),
        'Dead-zone of the DCM voltage, eq. (14) of Ahn et al. 2011: w_dz = m (u - bp - '
        'width) above bp + width, m (u - bn + width) below bn - width, 0 between. Tao & '
        'Kokotovic (1994). Exactly a change of the base entries deadzone_positive and '
        'deadzone_negative (same_as).',
        'small DCM voltages do nothing: the displacement (shaft torque Ti) stays at zero where '
        'the model already moves it; larger voltages act as if reduced by the width, a torque '
        'deficit largest at small voltages, in both directions alike.',
        same_as=('deadzone_positive', 'deadzone_negative')),
    Effect(
        'dcm_delay', 'displacement control mechanism of PM2 (command path)',
        (_p('dcm_delay', 'delay', 's', 0.0, (0.0, MAX_DELAY), 0.03,
            'dead time between the DCM voltage and the start of the displacement change',
            # 1 ms (half a 2 ms period): a displacement step of 0.5 in 0.3 s moves by 0.8 %
            # of its span in 1 ms, 1 N m of shaft torque at 140 bar
            resolution=1.0e-3),),
        'Transport delay of the DCM command: eq. (7) of Ahn et al. 2011 driven by u(t - Td) '
        'instead of u(t) (the servo valve and pilot stage of the fifth-order DCM that the '
        'paper reduces to a first-order lag, or the controller\'s output stage), resolved to '
        'the RK4 substep; before the first command the first command is held. Normey-Rico & '
        'Camacho (2007). The nominal model has no dead time.',
        'the shaft torque starts to change Td after every DCM voltage step (a pure shift of '
        'the torque response, no change of its shape or its final value); the speed follows '
        'later by as much.'),
    Effect(
        'volumetric_leakage', 'secondary unit PM2 (internal and case leakage)',
        (_p('volumetric_leakage', 'coefficient', 'm^3/(s Pa)', 0.0, (0.0, 2.0e-11), 1.5e-12,
            'extra laminar leakage conductance of PM2 from the HP line',
            # 2e-13 at 140 bar is 2.7e-6 m^3/s, which lowers ps by 0.12 bar in 2 s on the 20 L
            # accumulator: twice the transducer's A/D step
            resolution=2.0e-13),),
        'Volumetric loss of eqs. (3), (5) of Ahn et al. 2011: Qloss = (Cs + dCs) dp, drawn from '
        'the HP line in both modes. Ivantysyn & Ivantysynova (2001). Exactly a change of the '
        'base entry leakage (same_as).',
        'the HP pressure falls faster than the model (rises slower while charged or '
        'recovering), in proportion to dp, whatever the speed and displacement; speed and '
        'shaft torque as in the model for the same pressure.',
        same_as=('leakage',)),
    Effect(
        'torque_loss', 'secondary unit PM2 (mechanical-hydraulic losses)',
        (_p('torque_loss', 'torque', 'N m', 0.0, (0.0, 10.0), 1.0,
            'extra constant torque loss T0 of PM2, opposing the rotation',
            # 0.05 N m: the mean of the torque sensor's readings over a second resolves it
            resolution=0.05),),
        'Torque loss of eqs. (4), (6) of Ahn et al. 2011: Tloss = (T0 + dT0) + Cv |w| + Cf |Ti|, '
        'so Ta = Ti - Tloss sgn w. Ivantysyn & Ivantysynova (2001). Exactly a change of the '
        'base entry loss_torque (same_as).',
        'the measured shaft torque is below the model by dT0 motoring (above, in magnitude, '
        'pumping), the same at every speed and load; the flywheel accelerates less.',
        same_as=('loss_torque',)),
    Effect(
        'brake_torque_offset', 'hydraulic brake on the flywheel shaft (reducing valve u3)',
        (_p('brake_torque_offset', 'offset', 'N m', 0.0, (-10.0, 10.0), 2.0,
            'offset of the brake torque while the brake is commanded',
            # 0.1 N m held for 2 s of braking is 0.08 rad/s of speed, half an A/D step
            resolution=0.1),
         _p('brake_torque_offset', 'gain', '1', 0.0, (-0.3, 0.3), 0.05,
            'relative gain error of the brake torque against its command',
            # 0.5 % of a 20 N m brake: 0.1 N m
            resolution=5.0e-3)),
        'The brake of eq. (11) of Ahn et al. 2011 is a reducing valve driven open loop (u3, '
        'Sect. 4.1): its torque is T = max(0, (1 + gain) T_cmd + offset) while it is commanded '
        '(T_cmd > 0), 0 when it is not (the valve closed), opposing the rotation; a pressure '
        'offset of the reducing valve and a gain error of its command chain. Not the same as '
        'friction: it acts only while the brake is commanded.',
        'while braking the flywheel decelerates faster (offset, gain > 0) than the model, '
        'by (offset + gain T_cmd) / J; nothing when the brake is released; the shaft torque is '
        'as in the model for the same displacement.',
        sizes=2),
    Effect(
        'sensor_bias', 'speed sensor, torque sensor and HP pressure transducer (measurement '
        'only)',
        (_p('sensor_bias', 'speed', 'rad/s', 0.0, (-5.0, 5.0), 2.0,
            'zero offset of the speed reading (typical: 20 rpm, 0.7 % of the span)',
            # 0.05 rad/s is the speed sensor's noise (a third of its A/D step)
            resolution=0.05),
         _p('sensor_bias', 'torque', 'N m', 0.0, (-5.0, 5.0), 1.0,
            'zero offset of the shaft torque reading (typical: 0.5 % of the span)',
            # 0.05 N m: a quarter of the torque sensor's noise, half its A/D step
            resolution=0.05),
         _p('sensor_bias', 'pressure', 'Pa', 0.0, (-5.0e5, 5.0e5), 1.0e5,
            'zero offset of the HP pressure reading (typical: 0.4 % of the span)',
            # 1e4 Pa (0.1 bar): half the transducer's noise
            resolution=1.0e4)),
        'Zero offsets of the bench transducers (Fraden 2016): the published speed, shaft '
        'torque and HP pressure are the true ones plus an offset each (then noise, span and '
        'the A/D step). The model\'s states are the true ones; identification starts each '
        'window from the readings less the offsets. No base parameter acts on the '
        'measurement.',
        'a constant difference between measured and modelled signal at all times: a speed '
        'offset also at rest, a torque offset with the unit at zero displacement, a pressure '
        'offset at every pressure (and the accumulator\'s pressure swings slightly off).',
        sizes=3),
    Effect(
        'accumulator_precharge', 'HP gas accumulator (nitrogen precharge)',
        (_p('accumulator_precharge', 'change', '1', 0.0, (-0.3, 0.3), -0.1,
            'relative change of the precharge pressure p0 (gas lost or overfilled)',
            # 0.5 % of 120 bar moves the pressure swing of a 1 L draw at 140 bar by 0.6 %
            resolution=5.0e-3),),
        'Precharge pressure of eq. (8) of Ahn et al. 2011: p0 (1 + change) in p V^n = p0 V0^n '
        '(a gas accumulator loses precharge over time, Merritt 1967). With ps measured and the '
        'accumulator not empty it is exactly a gas volume V0 (1 + change)^(1/n) (see the '
        'module docstring): same_as gas_volume.',
        'the HP pressure swings more (change < 0) for the same oil drawn or stored: faster '
        'pressure fall while PM2 motors, faster rise while P1 charges.',
        same_as=('gas_volume',)),
)


__all__ = ['EFFECTS', 'MAX_DELAY']
