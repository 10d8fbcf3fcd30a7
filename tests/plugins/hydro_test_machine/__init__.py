"""``test_cylinder``: a third machine that only the tests use, to prove the plug-in shape.

This is a **test fixture, not a model from the literature**: a textbook-simple hydraulic
axis with round numbers, made so that a machine no generic module knows runs through the
plant, controller, reference and recorder nodes and ``hydro-identify fit | diagnose``. It is
registered by the checked-in distribution metadata ``tests/plugins/hydro_test_machine-0.1.
dist-info/entry_points.txt`` and found only when ``tests/plugins`` is on ``sys.path`` (or
``PYTHONPATH``).

The machine: a mass m on the rod of a vertical single-acting cylinder (one chamber, piston
area A, stroke s), lifted by the chamber pressure against gravity and a return spring, with
viscous friction and stiff end stops; a 3-way valve fills the chamber from the supply or
drains it to tank. State ``[x, v, p]``: rod position x (m, 0 = retracted, up), velocity v
(m/s), chamber pressure p (Pa gauge). Valve command u in [-1, 1].

Motion::

    m v' = p A - m g - k x - c v - F_c tanh(v / v_eps) + F_stop(x, v) + tau
    x'   = v

with F_stop = -k_s (x - clip(x, 0, s)) - d_s v while outside [0, s] (stiff springs at the
ends), tau an external force (0 here) and F_c the ``coulomb_friction`` effect (0 N nominal),
its signum smoothed by tanh(v / v_eps).

Chamber (volume V0 + A x, effective bulk modulus beta)::

    p' = beta / (V0 + A x) (Q - A v)

Valve (orifice law, made laminar near zero pressure drop so fixed-step RK4 stays stable
when the drop vanishes)::

    Q = K u g(ps - p)   for u >= 0 (supply -> chamber)
    Q = K u g(p)        for u <  0 (chamber -> tank)
    g(dp) = dp' / sqrt(dp' + p_lam),  dp' = max(dp, 0)

so g -> sqrt(dp) for dp >> p_lam (turbulent orifice) and g ~ dp / sqrt(p_lam) near 0.

Sensors: the rod position floored to 10 um counts (incremental encoder), the chamber pressure
with Gaussian noise (std 2e4 Pa, seeded by the adapter's seed); no velocity sensor.

Numbers (``params/test_cylinder.yaml``): m 20 kg, A 2e-4 m^2, s 0.3 m, V0 5e-5 m^3, beta 1 GPa,
ps 5 MPa, K 3e-8 m^3/(s sqrt(Pa)), k 2000 N/m, c 800 N s/m: the rod moves at about 0.23 m/s
at full opening, the oil column's mode is at about 25 Hz, and the proportional position loop
of family ``p`` at 200 Hz tracks a 0.15 m move in 2 s within 3 mm (under 1 mm rms).

Modules: :mod:`.plugin` (the entry-point object, light), :mod:`.params` (the one parameter
declaration, the file reader), :mod:`.model` (the batch RK4 kernel), :mod:`.effects`,
:mod:`.adapter` (the plant node's adapter), :mod:`.controllers` (family ``p``),
:mod:`.identification` (the model as ``hydro-identify`` sees it).
"""
