"""The effects library of the pneumatic rodless cylinder (:mod:`hydro_plants.effects` for what
an effect is).

Where the terms enter the model of
:mod:`hydro_plants.pneumatic_cylinder.kernels` (seed 001, eqs. (1)-(7); state ``[y, y', pa, pb,
spool]``), sizes in N, N s/m, V, kg and m^3/(s Pa), extra amounts not scaled by the orientation:

* friction of the slide, eq. (6): ``coulomb_friction``, ``viscous_friction``,
  ``stribeck_friction`` (the break-away peak above Fsf: stick-slip), ``friction_asymmetry``;
  the break-away force in each direction is never below that direction's Coulomb level;
* the valve: ``valve_deadzone`` (dead band of the spool drive, ahead of the spool lag),
  ``valve_asymmetry`` (exhaust edges' conductance);
* the cylinder: ``internal_leakage`` (across the piston seal, ISO 6358 form),
  ``external_leakage`` (both chambers to the atmosphere past the sealing band of the slotted
  barrel, ISO 6358 form), ``payload_mass`` (extra moving mass, and its weight when vertical).
"""
from __future__ import annotations

from hydro_plants.effects import Effect, effect_parameter as _p

# Extra sources for the pneumatic terms: X. Ning & G. M. Bone (seed 001), eq. (6) (stick-slip
# friction of the slide) and eqs. (1)-(2) (valve mass flows); ISO 6358-1:1989 / ISO 6358-2:2013
# (sonic conductance C and critical ratio b of an orifice, used for the leak paths); E. Richer &
# Y. Hurmuzlu, "A high performance pneumatic force actuator system: Part I - nonlinear
# mathematical model", ASME J. Dyn. Syst. Meas. Control 122, 2000 (valve, chamber and leakage
# model of pneumatic servos).

EFFECTS: tuple[Effect, ...] = (
    Effect(
        'coulomb_friction', 'slide (carriage bearings and piston seals, along the stroke)',
        (_p('coulomb_friction', 'force', 'N', 0.0, (0.0, 100.0), 15.0,
            'extra Coulomb friction force, opposing the sliding motion'),),
        'Coulomb friction: an extra force of constant magnitude opposing the sliding velocity, '
        'dFc sgn(y\'), added to Fcf of eq. (6) (seed 001) while sliding; the break-away force '
        'is never below the Coulomb level (static >= kinetic friction, Olsson et al. 1998): '
        'max(Fsf, Fcf + dFc). Olsson et al. (1998); Armstrong-Helouvry et al. (1994).',
        'while sliding the measured pressure difference pa - pb exceeds the model by dFc/A in '
        'the direction of motion (extending: pa - pb higher, retracting: lower), the same at '
        'every speed; the slide moves less far than the model for the same valve input, most '
        'at small inputs; zero at rest.'),
    Effect(
        'viscous_friction', 'slide (carriage bearings and piston seals, along the stroke)',
        (_p('viscous_friction', 'coefficient', 'N s/m', 0.0, (0.0, 500.0), 60.0,
            'extra viscous friction coefficient'),),
        'Viscous friction: dCv y\' added to Cvf y\' of eq. (6) (seed 001) while sliding. '
        'Olsson et al. (1998); Armstrong-Helouvry et al. (1994).',
        'pressure-difference residual proportional to the slide velocity (largest in the fast '
        'parts of a move, zero at rest), lower peak speeds; amplitude-dependent.'),
    Effect(
        'stribeck_friction', 'slide (break-away / stick-slip friction of the carriage and seals)',
        (_p('stribeck_friction', 'peak', 'N', 0.0, (0.0, 150.0), 49.0,
            'extra static (break-away) friction above the present break-away force'),),
        'Static friction peak (stick-slip): the force that breaks a stuck slide away rises '
        'from Fsf to Fsf + dFs in eq. (6) (seed 001: Fsf = 83 N against Fcf = 34 N on the '
        'rig), and the friction drops to the Coulomb level as soon as the slide moves: the '
        'Stribeck curve in its limit of a vanishing Stribeck velocity, which is the form of '
        'eq. (6). A Stribeck velocity is not a parameter here: at 500 Hz one count of the '
        '0.01 mm encoder per period is 5 mm/s, so a decay over a few mm/s is not resolved and '
        'trades against the peak. Armstrong-Helouvry et al. (1994); Olsson et al. (1998); '
        'stick-slip of pneumatic cylinders: Ning & Bone (seed 001, Sect. II).',
        'the slide stays stuck where the model already moves: at every reversal and start the '
        'measured pressure difference builds up further (|pa - pb| A up to Fsf + dFs) before '
        'the slide breaks away, then it jumps (the stored force accelerates it); the position '
        'residual is a staircase at reversals and dwells, the pressure residual peaks just '
        'before each break-away; none during sliding.'),
    Effect(
        'friction_asymmetry', 'slide (direction-dependent friction of the carriage and seals)',
        (_p('friction_asymmetry', 'force', 'N', 0.0, (-30.0, 30.0), 8.0,
            'extra friction extending (+y), the same amount less retracting'),),
        'Direction-dependent Coulomb friction: Fcf + dFa when extending (y\' > 0) and '
        'Fcf - dFa when retracting, i.e. dFa sgn(y\')^2 added to eq. (6) (seed 001) while '
        'sliding; the break-away force in each direction is at least that direction\'s '
        'Coulomb level. Olsson et al. (1998); Armstrong-Helouvry et al. (1994) (friction '
        'depends on the direction of motion).',
        'pressure-difference residual of the SAME sign in both directions while sliding '
        '(pa - pb above the model by dFa/A for dFa > 0), zero at rest; extending moves fall '
        'short, retracting moves overshoot.'),
    Effect(
        'valve_deadzone', 'proportional valve (spool drive dead band)',
        (_p('valve_deadzone', 'width', 'V', 0.0, (0.0, 0.5), 0.1,
            'half-width of the dead band of the command: the spool stays centred for '
            '|u| < width'),),
        'Dead band of the spool drive (spool stiction, driver offset): the spool is driven by '
        'u - w sgn(u) for |u| > w and stays centred below (dead-zone of slope 1, Tao & '
        'Kokotovic 1996), ahead of the spool lag; the centred open-centre spool still passes '
        'its underlap flows (B9). Jelali & Kroll (2003); Tao & Kokotovic (1996).',
        'small commands do nothing: the chamber pressures stay at the null pressure and the '
        'slide does not move where the model already does; larger commands act as if reduced '
        'by w (a speed deficit largest at small |u|); symmetric in direction, no lag.'),
    Effect(
        'valve_asymmetry', 'proportional valve (exhaust metering edges A -> R, B -> R)',
        (_p('valve_asymmetry', 'ratio', '1', 0.0, (-0.5, 0.5), -0.2,
            'relative change of the exhaust edges\' sonic conductance: Ce -> Ce (1 + ratio)'),),
        'Unequal supply and exhaust metering edges: the exhaust conductance of (B9) is '
        'Ce (1 + ratio) for both chambers while the supply edges keep Cs, in the ISO 6358 '
        'flow (B8). Richer & Hurmuzlu (2000) (valve orifice areas); ISO 6358.',
        'the null pressure of both chambers moves (higher for ratio < 0: less exhaust), so '
        'measured pa and pb sit above (below) the model at rest and at small commands, in '
        'both chambers alike; exhausting moves slower (ratio < 0); symmetric in direction.'),
    Effect(
        'internal_leakage', 'cylinder (piston seal, chamber A to chamber B)',
        (_p('internal_leakage', 'conductance', 'm^3/(s Pa)', 0.0, (0.0, 3.0e-10), 5.0e-11,
            'sonic conductance of the leak path across the piston seal'),),
        'Leakage across the piston seal: a small orifice of sonic conductance Cl from the '
        'higher to the lower chamber pressure in the ISO 6358 form (B8) of the valve edges, '
        'subtracted from one chamber\'s mass flow (1)-(2) and added to the other\'s. '
        'Richer & Hurmuzlu (2000); ISO 6358.',
        'the chamber pressures approach each other: the pressure difference the valve builds '
        'to break the slide away or hold a load is lower than in the model, most at large '
        'pressure differences; a stuck slide breaks away later; the null pressures are '
        'unchanged.'),
    Effect(
        'payload_mass', 'slide (payload on the carriage)',
        (_p('payload_mass', 'mass', 'kg', 0.0, (0.0, 20.0), 2.0,
            'extra mass moving with the slide'),),
        'Extra moving mass: M + m in eq. (7) (seed 001) and, vertical, the gravity load of '
        'eq. (5) F_l (M + m) / M = -(M + m) g. Newton\'s second law.',
        'a slower, more oscillatory response to valve steps (lower pneumatic natural '
        'frequency, larger pressure swings during accelerations); vertical: the chamber '
        'pressure difference at rest is higher by m g / A; no effect at rest horizontally.'),
    Effect(
        'external_leakage', 'cylinder (sealing band of the slotted barrel, both chambers to '
        'atmosphere)',
        (_p('external_leakage', 'conductance', 'm^3/(s Pa)', 0.0, (0.0, 3.0e-10), 5.0e-11,
            'sonic conductance of each chamber\'s leak path to the atmosphere'),),
        'Leakage to the atmosphere: in a rodless cylinder the slot of the barrel is closed by '
        'a sealing band that the carriage lifts and lays back, and worn band seals leak from '
        'both chambers to the outside. Each chamber loses the flow of an orifice of sonic '
        'conductance Cx to the atmosphere in the ISO 6358 form (B8), subtracted from its mass '
        'flow (1)-(2). Richer & Hurmuzlu (2000); ISO 6358.',
        'both chamber pressures sit below the model, most at high pressure (the null pressure '
        'and a held load\'s pressures fall; a chamber being filled rises more slowly); the '
        'pressure difference is almost unchanged (unlike internal leakage, which pulls the two '
        'pressures together); the slide moves much as in the model.'),
)


__all__ = ['EFFECTS']
