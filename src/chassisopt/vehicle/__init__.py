"""Built-in vehicle physics: component laws, road and tyre inputs, and the built-in models.

Every function is vectorised over designs (rows) and works in SI units; the
equations are documented in ``docs/physics.md`` and the design variables in
``docs/variables.md``. Layout:

- shared building blocks: :mod:`~chassisopt.vehicle.laws` (the component laws
  every model calls: springs and stops, bushings, dampers, friction, rubber,
  tyre contact), :mod:`~chassisopt.vehicle.components` (the same laws with
  argument checks), :mod:`~chassisopt.vehicle.road` (cleat, potholes, ISO 8608),
  :mod:`~chassisopt.vehicle.road_cache` (the road tables of a model),
  :mod:`~chassisopt.vehicle.tyre` (enveloping), :mod:`~chassisopt.vehicle.magic_formula`
  and :mod:`~chassisopt.vehicle.tir` (Magic Formula tyre), :mod:`~chassisopt.vehicle.comfort`
  (ISO 2631, re-exported from :mod:`chassisopt.iso2631`), :mod:`~chassisopt.vehicle.integrate`
  (batched RK4), :mod:`~chassisopt.vehicle.reference_car` and
  :mod:`~chassisopt.vehicle.parameter` (the reference data);
- the models, one package each, laid out alike (``parameters``, ``equations``,
  road inputs or metrics, ``modes``, ``model``): :mod:`~chassisopt.vehicle.quarter_car`,
  :mod:`~chassisopt.vehicle.full_car`, :mod:`~chassisopt.vehicle.handling`,
  :mod:`~chassisopt.vehicle.powertrain`; :mod:`~chassisopt.vehicle.body_suspension`
  combines the ride and handling models on one design.
"""
