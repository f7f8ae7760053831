"""flightworthy: plan a 3-D UAV path over terrain, fly it in JSBSim, check whether a real aircraft can fly it.

The ground floor: modules every package may import, that import nothing of the project
(``tests/test_architecture.py`` checks both): :mod:`flightworthy.settings` (the one settings
engine), :mod:`flightworthy.geodesy` (WGS 84), :mod:`flightworthy.arrays` (read-only arrays) and
:mod:`flightworthy.protocols` (the seams: terrain, plant, controller, optimizer).
"""
