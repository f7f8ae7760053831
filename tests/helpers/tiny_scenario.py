"""The tests' small valid scenario: a 1 km map with one hill, the aerosonde from corner to corner.

Its sections are the ones every use needs; each use adds its own (``tests/conftest.py`` a light
wind, the fuzz's hostile classes nothing, the interrupt driver aircraft-mode limits and a small budget).
"""

TINY_BODY = """[terrain]
kind = "gaussian"
size_m = [1000.0, 1000.0]
ceiling_m = 400.0
peaks = [ { x_m = 500.0, y_m = 500.0, h_m = 60.0, sx_m = 150.0, sy_m = 150.0 } ]
[start]
position_m = [100.0, 100.0, 120.0]
[goal]
position_m = [900.0, 900.0, 120.0]
[aircraft]
name = "aerosonde"
"""
