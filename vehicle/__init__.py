"""Vehicle models: parameters (``params``), the 1/8-car unit and vehicle (``eighth_car``),
and the form a vehicle takes in a coupled model (``parts``).

Import from the modules; the package itself imports nothing, so that reading a
configuration does not load the numerics.
"""

__all__: list[str] = []
