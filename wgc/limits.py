"""Every cap that keeps one request (CLI call, app callback) bounded, in one place.

The app and the CLI both validate against these numbers; the README lists them.
The web server adds one of its own: the largest request body it reads.
"""

__all__ = [
    "MAX_GRID_POINTS", "MAX_OMEGA_SEARCH_RAD_S", "MAX_TAU_S", "MAX_MAP_SIDE",
    "MAX_SAMPLES", "MAX_DURATION_S", "MIN_DT_S", "MAX_DT_S", "MAX_SPEED_MPS", "MAX_SWEEP_STEPS",
    "MODEL_BOUNDS", "MAX_OPTIMIZE_ITERATIONS", "MAX_OPTIMIZE_POPSIZE", "MAX_POLISH_EVALUATIONS",
    "MAX_BENCH_REPEAT", "MAX_REQUEST_BYTES",
]

#: frequency grid points of one boundary locus (omega = d, 2d, ..., omega_max)
MAX_GRID_POINTS = 200_000
#: the locus must return to the real-root line below this frequency
MAX_OMEGA_SEARCH_RAD_S = 1000.0
#: largest input delay accepted
MAX_TAU_S = 2.0
#: largest side of a stability map (cells per axis)
MAX_MAP_SIDE = 400
#: simulation caps
MAX_SAMPLES = 2_000_000
MAX_DURATION_S = 300.0
MIN_DT_S = 1e-4
#: coarser steps cannot carry the wheel-hop dynamics (about 10 Hz) or the road band
MAX_DT_S = 1e-2
MAX_SPEED_MPS = 100.0
#: delay sweep
MAX_SWEEP_STEPS = 201
#: physical parameters of the quarter car: (lowest, highest) accepted, SI units
MODEL_BOUNDS = {
    "m1": (1.0, 10_000.0),       # kg, sprung (body) mass
    "m2": (0.5, 2_000.0),        # kg, unsprung (wheel) mass
    "k1": (10.0, 1e7),           # N/m, suspension spring
    "k2": (100.0, 1e8),          # N/m, tire spring
    "c1": (0.0, 1e6),            # N s/m, suspension damper (0 allowed: undamped)
}
#: optimiser budget (``python -m wgc optimize``, the app's Optimise button)
MAX_OPTIMIZE_ITERATIONS = 1000
MAX_OPTIMIZE_POPSIZE = 50
MAX_POLISH_EVALUATIONS = 20_000
#: ``python -m wgc bench --repeat``
MAX_BENCH_REPEAT = 1000
#: largest HTTP request body the app reads (Flask's MAX_CONTENT_LENGTH; larger gets 413).
#: The design page's biggest callback request is a few kB.
MAX_REQUEST_BYTES = 64 * 1024
