"""The bounds of every input, in one place: scenario and batch files, flight logs, the command line.

Each bound follows from the physics or from the machine; docs/scenario-format.md ("Bounds") gives
the reason for each. The planners' own bounds (population, iterations, evaluations) live beside
their settings in :mod:`planners.optimizer`. Imports nothing, so the CLI's argument parsers may
use it at no start-up cost.
"""

from __future__ import annotations

# ---- files
MAX_NAME_CHARS = 64  # names become folder and file names (255 bytes on common file systems, with room to nest)
MAX_DESCRIPTION_CHARS = 2000
MAX_FILE_BYTES = 4 * 2**20  # a scenario or batch file (200 listed peaks are ~20 kB of TOML)
MAX_NESTING = 16  # tables and arrays inside each other; a scenario needs 3 (terrain.peaks[i])

# ---- map and terrain
MIN_MAP_SIDE_M = 1.0
MAX_MAP_SIDE_M = 200_000.0  # 200 km: the diagonal (283 km) is flown within MAX_FLIGHT_S by the slowest airframe
MAX_CEILING_M = 20_000.0  # the airframes' envelopes are measured from 0 to 20 km
MAX_PEAKS = 200  # the paper has 20; the fitness holds population x samples x peaks terms at once
MAX_PEAK_HEIGHT_M = 20_000.0  # no terrain rises above the airspace the envelopes cover (Everest: 8849 m)
MIN_PEAK_SLOPE_M = 0.1  # a narrower peak is a spike no sample spacing resolves
MAX_PEAK_SLOPE_M = 1_000_000.0
PEAK_CENTRE_MAP_WIDTHS = 1.0  # a centre at most one map width outside the map (farther ones only tilt it)

# ---- planner
MAX_WAYPOINTS = 50  # inner waypoints: 150 decision variables (the paper's 4: 12)
MAX_SAMPLES = 1000  # spline samples: a sample every 0.1 % of the path
MAX_PLUGIN_CHARS = 200  # "package.module:Name"

# ---- limits
MIN_CURVATURE_PER_M, MAX_CURVATURE_PER_M = 1e-5, 10.0  # turn radius from 0.1 m to 100 km
MIN_SLOPE_LIMIT_DEG = 0.1  # a climb or descent limit below 0.1 deg forbids crossing any terrain
MIN_PLANNING_MARGIN = 0.1  # planning to less than a tenth of the aircraft's limits asks for straight lines
MIN_CORRIDOR_M, MAX_CORRIDOR_M = 0.1, 10_000.0

# ---- controller and flight
MIN_RATE_HZ = 1.0  # an aircraft at 55 m/s moves 55 m between commands at 1 Hz: no slower control holds a corridor
MAX_RATE_HZ = 120.0  # the fastest default plant step (c172p); the flight also holds it to its own plant's rate
MAX_WIND_MPS = 100.0  # the strongest jet-stream core; also the cap of `fly --wind`
MIN_GOAL_RADIUS_M, MAX_GOAL_RADIUS_M = 1.0, 10_000.0
MIN_FLIGHT_S = 1.0
MAX_FLIGHT_S = 43_200.0  # 12 h of simulated flight: JSBSim at 120 Hz is 5.2 million plant steps

# ---- batch
MAX_SEEDS = 1000
MAX_BATCH_SCENARIOS = 1000
# Flights of one plan in turbulence (``turbulence_seeds``, ``--monte-carlo``): at 1000 the 95 % Wilson interval of
# P(FLYABLE) is at most 6.2 points wide, finer than the turbulence model is faithful; each flight is a full
# simulation (the 30 s golden flight: 0.05-0.2 s of CPU; a 10 min c172p flight: about a minute).
MAX_TURBULENCE_SEEDS = 1000
MAX_SEED = 2**63 - 1  # numpy's SeedSequence takes any non-negative integer; path.json and TOML hold 64 bits
MAX_WORKERS = 1024  # more processes than any one machine has cores; a cluster is given by --dask-address
MAX_REPLICATES = 100_000  # the initialization study's swarms per method (the paper's Table 1 used 500)

# ---- exports
# A mission's legs within 1 cm of the plan: finer than any autopilot's position estimate; at most the widest corridor.
MIN_EXPORT_TOLERANCE_M, MAX_EXPORT_TOLERANCE_M = 0.01, MAX_CORRIDOR_M

# ---- flight logs (``check``)
MIN_LOG_SAMPLES = 2  # a trajectory has at least one time step
MAX_LOG_ROWS = 10_000_000  # MAX_FLIGHT_S at ~230 Hz
MIN_LOG_STEP_S = 1e-4  # 10 kHz, faster than any simulator or flight recorder logs
MAX_LOG_STEP_S = 10.0  # a gap of 10 s is 550 m at the c172p's cruise: the trajectory is not known in between
MAX_LOG_SPAN_S = MAX_FLIGHT_S
MAX_COORDINATE_M = 1e7  # ~ the Earth's radius: no local ENU position (a log's or a path's) is farther from its origin
# No airframe here flies faster than the speed of sound at sea level; add the strongest wind.
MAX_GROUND_SPEED_MPS = 340.0 + MAX_WIND_MPS
MIN_TERRAIN_TOLERANCE_M = 5.0  # a logged terrain_m may differ from the scenario's terrain by this much
TERRAIN_TOLERANCE_FRACTION = 0.02  # ... or by this fraction of the terrain's relief, if larger
