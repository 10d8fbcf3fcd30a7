"""The effects library of the forestry crane boom (:mod:`hydro_plants.effects` for what an
effect is).

Where the terms enter the model of
:mod:`hydro_plants.forestry_crane.kernels` (state ``[q, q', pA, pB, spool, reading, tau_k,
delta']``):

* friction (joint torque, added to (A4)): ``coulomb_friction``, ``viscous_friction``,
  ``stribeck_friction``, ``friction_asymmetry``;
* the valve command chain, in this order: command ``u`` -> ``transport_delay`` (dead time)
  -> ``valve_hysteresis`` (play on the spool) -> ``valve_saturation`` (spool travel limit)
  -> ``valve_deadzone`` (spool overlap) -> orifice law (A15) with ``valve_asymmetry``
  scaling K-;
* chamber flows (A11)-(A12): ``internal_leakage`` (A -> B), ``external_leakage`` (A -> out);
* mechanics: ``payload_mass`` (point mass at the tip, th1..th4), ``structural_compliance``
  (two-mass elastic boom: the cylinder side and the boom mass joined by a torsion spring);
* the position measurement chain: ``backlash`` (play in the transmission from the boom joint
  to the angle sensor) then ``sensor_bias`` (zero offset), then the encoder's quantisation.

Sources: see :mod:`hydro_plants.effects`.
"""
from __future__ import annotations

import numpy as np

from hydro_plants.effects import Effect, effect_parameter as _p

# Below this compliance (rad/(N m), i.e. stiffer than 1e9 N m/rad: < 10 urad of deflection
# under the boom's gravity torque) the boom is integrated as rigid (the elastic mode would be
# too fast for the fixed RK4 step). Used by the kernels.
RIGID_COMPLIANCE = 1.0e-9
# Longest dead time the kernels' delay lines are sized for (s); = the bound below.
MAX_DELAY = 0.1

EFFECTS: tuple[Effect, ...] = (
    Effect(
        'coulomb_friction', 'boom joint (lift cylinder seals and joint pins, as joint torque)',
        (_p('coulomb_friction', 'torque', 'N m', 0.0, (0.0, 3000.0), 500.0,
            'extra Coulomb friction torque Fc, opposing the motion'),),
        'Coulomb friction: a torque of constant magnitude opposing the joint velocity, '
        'tau_f = dFc sgn(q\'), added to the base friction (A4) with the same smooth signum '
        'tanh(q\'/v_eps) (zero at rest). Classical friction model, Olsson et al. (1998);'
        ' Armstrong-Helouvry et al. (1994); for hydraulic cylinders (seal friction) '
        'Jelali & Kroll (2003).',
        'chamber A pressure: while moving, measured pA is above the model when lifting and '
        'below it when lowering by the same amount dFc/(J AA), independent of speed (a '
        'direction-dependent offset, sign of q\'); zero at rest; position: both directions '
        'slightly slower (dp across the valve changes), small commands barely start the '
        'boom.'),
    Effect(
        'viscous_friction', 'boom joint (lift cylinder seals and joint pins, as joint torque)',
        (_p('viscous_friction', 'coefficient', 'N m s/rad', 0.0, (0.0, 30000.0), 2500.0,
            'extra viscous friction coefficient Fv'),),
        'Viscous (linear) friction: tau_f = dFv q\', added to the viscous term of (A4). '
        'Olsson et al. (1998); Merritt (1967) (viscous damping of the '
        'actuator); Jelali & Kroll (2003).',
        'chamber A pressure residual proportional to the joint velocity: grows linearly with '
        'speed, positive when lifting, negative when lowering, zero at rest and at constant '
        'low speed; amplitude-dependent (large commands show it most); slightly lower speeds.'),
    Effect(
        'stribeck_friction', 'boom joint (lift cylinder seals, low-speed friction)',
        (_p('stribeck_friction', 'peak', 'N m', 0.0, (0.0, 3000.0), 400.0,
            'extra static friction above the Coulomb level at zero speed (Fs - Fc)'),
         _p('stribeck_friction', 'speed', 'rad/s', 0.02, (0.002, 0.2), 0.02,
            'Stribeck velocity vs: the peak decays as exp(-(q\'/vs)^2)')),
        'Stribeck effect: at low speed friction rises from the Coulomb level to the static '
        'level, tau_f = (Fs - Fc) exp(-(q\'/vs)^2) sgn(q\') (Gaussian Stribeck curve, '
        'delta = 2), with the smooth signum of (A4). Armstrong-Helouvry et al. (1994); '
        'Olsson et al. (1998); measured on hydraulic cylinders e.g. Jelali & Kroll '
        '(2003).',
        'residual concentrated at low joint speed |q\'| < ~3 vs: breakaway from rest needs '
        'more chamber A pressure (measured pA above the model just before motion starts when '
        'lifting, below when lowering), motion starts late and jerky (stick-slip) at slow '
        'commands; negligible at high speed; direction of the pressure residual follows '
        'sgn(q\').'),
    Effect(
        'friction_asymmetry', 'boom joint (direction-dependent friction of the lift cylinder)',
        (_p('friction_asymmetry', 'torque', 'N m', 0.0, (-1500.0, 1500.0), 250.0,
            'extra direction-independent friction offset dFc while moving (more friction '
            'lifting, less lowering when positive)'),),
        'Asymmetric Coulomb friction: the friction level differs between directions, '
        'tau_f = dFc_a sgn(q\')^2, i.e. Fc + dFc_a when extending and Fc - dFc_a when '
        'retracting, added to the asymmetry term of (A4) (zero at rest). Direction-dependent '
        'friction of cylinders (seal pressure differs with the loaded chamber), Jelali & '
        'Kroll (2003); Olsson et al. (1998).',
        'chamber A pressure residual of the SAME sign in both directions while moving '
        '(measured pA above the model by dFc_a/(J AA) whether lifting or lowering for '
        'dFc_a > 0), zero at rest, independent of speed; position: lifting slower, lowering '
        'faster.'),
    Effect(
        'valve_deadzone', 'boom valve (spool overlap)',
        (_p('valve_deadzone', 'width', '1 (normalised command)', 0.0, (0.0, 0.4), 0.06,
            'half-width of the dead band: no flow for |u| < width'),),
        'Spool overlap: the orifice opens only after the spool has travelled the overlap, '
        'opening = u - w sgn(u) for |u| > w, 0 otherwise (dead-zone of slope 1 on the '
        'normalised spool command). Merritt (1967) (overlapped valves); Jelali & Kroll '
        '(2003); dead-zone model of Tao & Kokotovic (1994, 1996).',
        'position: no motion for commands |u| < width where the model moves; at larger '
        'commands a speed deficit of K w sqrt(dp) (the command is offset by w), so the '
        'relative error is largest at small |u|; symmetric in direction; pressures at rest '
        'unaffected; an amplitude-dependent, not time-lagged, residual.'),
    Effect(
        'valve_hysteresis', 'boom valve (spool hysteresis)',
        (_p('valve_hysteresis', 'width', '1 (normalised command)', 0.0, (0.0, 0.3), 0.04,
            'full width of the hysteresis loop (the spool play is +-width/2)'),),
        'Valve hysteresis (spool friction, magnetic hysteresis of the solenoid) as a play '
        '(backlash) operator on the spool: y(t) = min(u + r, max(u - r, y(t-))) with '
        'r = width/2, so the spool lags the command by up to r against the direction of the '
        'last command change. Play operator: Krasnosel\'skii & Pokrovskii (1989); valve '
        'hysteresis: Jelali & Kroll (2003); Tao & Kokotovic (1996).',
        'direction-dependent lag of the flow: while the command rises the spool trails it by '
        'width/2 (and leads it by width/2 while it falls), and after every reversal of the '
        'command the spool stands still until the command has moved back by the full width; '
        'the residual (position, chamber A pressure) has the sign of the last command '
        'change, is largest right after reversals, and lasts width/|du/dt| (longer for slow '
        'commands); steps larger than the width only see a constant offset of width/2.'),
    Effect(
        'valve_saturation', 'boom valve (spool travel limit)',
        (_p('valve_saturation', 'limit', '1 (normalised command)', 1.0, (0.3, 1.0), 0.8,
            'largest spool opening reached, as a fraction of the rated command (1 = none)'),),
        'Spool travel (or pilot pressure) limit: the spool position saturates, '
        'y = clip(u, -limit, limit), so the flow never exceeds K limit sqrt(dp). Saturation '
        'nonlinearity, Jelali & Kroll (2003); Merritt (1967).',
        'position: speed plateaus at |u| > limit (lower maximum speed in both directions, '
        'the model is faster), no effect at |u| < limit; amplitude-dependent, symmetric in '
        'direction, no lag; chamber A pressure residual only during large-command motion.'),
    Effect(
        'valve_asymmetry', 'boom valve (retract metering edge A -> T)',
        (_p('valve_asymmetry', 'ratio', '1', 0.0, (-0.6, 0.6), -0.15,
            'relative change of the retract flow gain: K- -> K- (1 + ratio)'),),
        'Asymmetric metering edges: the A -> T orifice gain differs from the nominal, '
        'Q = K- (1 + ratio) u sqrt(pA - pT) for u < 0 in the orifice law (A15). Merritt '
        '(1967) (orifice equation); Jelali & Kroll (2003) (unsymmetrical valves).',
        'position: retraction (lowering, u < 0) speed scaled by (1 + ratio), i.e. slower '
        'lowering for ratio < 0, proportional to |u|; lifting unaffected; the position '
        'residual integrates during lowering only; direction-dependent, amplitude-'
        'proportional, no lag.'),
    Effect(
        'internal_leakage', 'boom cylinder (piston seal, chamber A to chamber B)',
        (_p('internal_leakage', 'coefficient', 'm^3/(s Pa)', 0.0, (0.0, 2.0e-11), 1.5e-12,
            'extra laminar leakage conductance Cil across the piston'),),
        'Laminar leakage across the piston seal: Q = Cil (pA - pB) from chamber A to chamber '
        'B, added to (A11)-(A12). Merritt (1967) (leakage coefficients of actuators); '
        'Jelali & Kroll (2003).',
        'with the valve closed the loaded boom creeps down faster (sink rate ~ Cil pA/AA), '
        'the position residual growing linearly in time; during motion a downward speed '
        'offset proportional to the load pressure, not direction-dependent. Chamber B rises '
        'only by RB times the net leak flow into it (tens of Pa: B is vented to tank through '
        'RB), so on this boom internal and external leakage look almost alike; the leak '
        'depends on pA - pB rather than on pA.'),
    Effect(
        'external_leakage',
        'boom cylinder chamber A (A-side hose, fittings, port seals: A to outside)',
        (_p('external_leakage', 'coefficient', 'm^3/(s Pa)', 0.0, (0.0, 2.0e-11), 5.0e-13,
            'extra laminar leakage conductance Cel from chamber A to the outside'),),
        'Laminar external leakage: Q = Cel pA out of chamber A (to drain/atmosphere), added '
        'to (A11). Merritt (1967); Jelali & Kroll (2003).',
        'with the valve closed the loaded boom creeps down faster (sink rate ~ Cel pA/AA), '
        'the position residual growing linearly in time; a speed offset proportional to pA '
        'during motion. Chamber B dips slightly below the model (it is refilled from tank as '
        'the rod retracts; tens of Pa), the opposite sign to internal leakage, but both are '
        'far below pressure-transducer noise: on this boom the two leakages differ mainly by '
        'the pressure they depend on (pA vs pA - pB, and pB stays small).'),
    Effect(
        'transport_delay', 'boom valve command (bus, pilot line and spool dead time)',
        (_p('transport_delay', 'delay', 's', 0.0, (0.0, MAX_DELAY), 0.02,
            'dead time between the command and the spool'),),
        'Pure dead time on the valve command: u_v(t) = u(t - Td) (communication bus, pilot '
        'hydraulics, spool actuation), Jelali & Kroll (2003); dead-time processes: '
        'Normey-Rico & Camacho (2007). Integrated exactly per RK4 substep (average of the '
        'delayed piecewise-constant command over each substep); before the start the first '
        'command is held (kernels.simulate_batch) or the valve was neutral (ForestryCrane '
        'after reset).',
        'every signal responds Td later than the model after each command change: residuals '
        '(position, chamber A pressure) are largest right after command steps and correlate '
        'with the command change at a lag of Td; amplitude- and direction-independent; no '
        'steady-state error.'),
    Effect(
        'sensor_bias', 'boom joint angle sensor (zero offset)',
        (_p('sensor_bias', 'offset', 'rad', 0.0, (-0.1, 0.1), 0.01,
            'constant offset of the position reading: reading = q + offset'),),
        'Zero-offset error of the angle transducer (mounting/zeroing error): the measurement '
        'equation y = q + b, the physics unchanged. A standard output-offset disturbance of '
        'system identification (L. Ljung, System Identification, 2nd ed., 1999); it acts on '
        'the measurement only (kernels state ``reading``; sensors quantise it).',
        'measured position offset by a constant in every sample, in both directions and at '
        'rest; pressures unaffected (consistent with the true angle: gravity and cylinder '
        'geometry evaluated at q = reading - offset); the end stops appear shifted by the '
        'offset.'),
    Effect(
        'backlash', 'boom joint angle sensor transmission (play between joint and sensor)',
        (_p('backlash', 'gap', 'rad', 0.0, (0.0, 0.05), 0.006,
            'total play in the transmission from the boom joint to the angle sensor'),),
        'Backlash as the kinematic play operator (Tao & Kokotovic 1993/1996; dead-band model, '
        'Nordin & Gutman 2002): the driven side follows only after the driving side has '
        'crossed the gap, y = min(q + g/2, max(q - g/2, y-)). It is placed in the '
        'transmission from the boom joint to the angle sensor (sensor linkage/gearing, low '
        'inertia and friction-held, for which the kinematic play model is exact). A play in '
        'the cylinder pins themselves is not observable on this boom: gravity keeps the '
        'cylinder in compression at every angle, so that clearance never opens.',
        'measured position lags the true motion by up to the gap after every reversal of the '
        'motion direction (a flat reading for gap/|q\'| s), then follows with an offset of '
        '-+gap/2 against the direction of motion; pressures unaffected (they follow the true '
        'motion); direction-dependent lag, amplitude-independent.'),
    Effect(
        'structural_compliance', 'boom structure (elasticity between the cylinder attachment '
                                 'and the boom mass)',
        (_p('structural_compliance', 'compliance', 'rad/(N m)', 0.0, (0.0, 2.0e-6), 2.0e-7,
            'torsional compliance 1/k between the cylinder side and the boom mass (0 = rigid; '
            'below 1e-9 integrated as rigid)'),
         _p('structural_compliance', 'damping_ratio', '1', 0.05, (0.0, 0.5), 0.05,
            'structural damping ratio of the elastic mode'),
         _p('structural_compliance', 'inertia_share', '1', 0.3, (0.05, 0.95), 0.3,
            'share of the boom inertia on the cylinder (joint, encoder) side')),
        'Elastic-joint (two-mass) model, Spong (1987): the cylinder drives the joint side '
        '(inertia a M, friction, encoder) and a torsion spring k = 1/c with damping '
        'd = 2 zeta sqrt(k J_eff) carries the boom mass ((1 - a) M, gravity, external load): '
        'a M q\'\' = J F - Ff - tau_s, (1 - a) M psi\'\' = tau_s - G(psi) + tau_ext, '
        'tau_s = k (q - psi) + d (q\' - psi\'). Rigid limit c -> 0 is the nominal (A1). '
        'Elastic load dynamics of hydraulic drives: Jelali & Kroll (2003).',
        'an extra, lightly damped oscillation mode (tens of Hz for typical stiffness) in the '
        'chamber pressures and the joint position after command steps and load changes, and '
        'a lower hydraulic (first) natural frequency; a small static deflection under the '
        'gravity torque; residual oscillates at a frequency the rigid model does not have.'),
    Effect(
        'payload_mass', 'boom tip (grapple load)',
        (_p('payload_mass', 'mass', 'kg', 0.0, (0.0, 1000.0), 150.0,
            'extra point mass at the boom tip'),),
        'Point mass at the tip: the rigid-body constants of (A2)-(A3) change as for an extra '
        'tip mass m, th1 += m (l2^2 + l3^2), th2 += m l2, th3 += m l3, th4 += m l2 l3 '
        '(l3 with the telescope opening), exactly as params.rigid_body_constants does for '
        'the payload (La Hera & Ortiz Morales 2015, seed 000).',
        'chamber A pressure at rest higher than the model (more gravity torque, G/(J AA) '
        'grows with m, dependent on q through cos q and cos(q + q3)); lifting slower and '
        'lowering faster (the pressure drop across the valve changes); lower hydraulic '
        'natural frequency; residual present at rest and in motion, not direction-dependent '
        'in pA.'),
)


def measured_position(states: np.ndarray) -> np.ndarray:
    """The position reading (rad, before the encoder's quantisation) of crane states (..., nx):
    the ``reading`` state (backlash play and sensor bias applied) when the states carry it,
    else the joint angle. What an output-error comparison with a measured position needs."""
    s = np.asarray(states)
    from hydro_plants.forestry_crane import kernels as k
    return s[..., k.READING] if s.shape[-1] > k.READING else s[..., 0]


__all__ = ['EFFECTS', 'MAX_DELAY', 'RIGID_COMPLIANCE', 'measured_position']
