"""The effects catalogue of the test cylinder (a test fixture, not a model from the
literature): one effect, extra Coulomb friction on the rod.

Its parameter is an entry of the flat parameter vector (field ``coulomb_friction.force``);
at its neutral value 0 N the model is the nominal one bit for bit (the kernel adds
``0.0 * tanh(...)``, which is exactly 0).
"""
from __future__ import annotations

from hydro_plants.effects import Effect, EffectParameter

EFFECTS: tuple[Effect, ...] = (
    Effect(
        'coulomb_friction', 'rod (cylinder seals and rod guide)',
        (EffectParameter('force', 'coulomb_friction.force', 'N', 0.0, (0.0, 300.0), 40.0,
                         'Coulomb friction force F_c opposing the rod velocity'),),
        'Coulomb friction: a force of constant magnitude opposing the motion, '
        'F = -F_c sgn(v), with the smooth signum tanh(v / v_eps) (zero at rest). Classical '
        'friction model (Olsson et al. 1998; Armstrong-Helouvry et al. 1994).',
        'chamber pressure: while moving, measured p is above the model when extending and '
        'below it when retracting by the same amount F_c / A, independent of speed (a '
        'direction-dependent offset, sign of v); zero at rest; position: both directions '
        'slightly slower.'),
)

__all__ = ['EFFECTS']
