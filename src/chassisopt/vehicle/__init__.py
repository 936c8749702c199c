"""Built-in vehicle physics: component force laws, road inputs, tyre enveloping, ISO 2631 comfort.

Every function is vectorised over designs (rows) and works in SI units; the
equations are traceable to ``docs/physics.md``. The submodules are
:mod:`~chassisopt.vehicle.components`, :mod:`~chassisopt.vehicle.road`,
:mod:`~chassisopt.vehicle.tyre` and :mod:`~chassisopt.vehicle.comfort`.
"""
