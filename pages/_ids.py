"""Component ids of the app, defined once and used by the pages and the tests."""

__all__ = [
    "NAV", "NAV_DESIGN", "NAV_METHOD", "NAV_SWEEP", "NAV_LINK", "FIELD", "FIELD_ERROR", "FIELD_HINT", "CENTER", "ROAD", "PRESET", "GAIN", "GAIN_APPLY", "GAIN_ERROR",
    "BACK_TO_WGC", "URL", "NAVIGATION", "SELECTION", "DRAWN", "SHOWN_GAINS", "PD_GRAPH", "PI_GRAPH", "TIME_GRAPH",
    "PSD_GRAPH", "RMS_TABLE", "READOUT", "BANNER", "DESIGN_ERROR", "DOWNLOAD_DESIGN",
    "DOWNLOAD_BOUNDARY", "DOWNLOAD_SIMULATION", "DOWNLOAD", "LAST_QUERY", "METHOD_TABLE",
    "METHOD_EQUATIONS", "OPTIMISE", "OPTIMISE_CANCEL", "OPTIMISE_PROGRESS", "OPTIMISE_STATUS",
    "OPTIMUM", "OPTIMUM_NOTE", "USE_OPTIMUM", "COMPARE", "COMPARE_FASTEST", "COMPARE_TABLE",
]

# -- app shell (app.py) -----------------------------------------------------------------------
NAV = "nav"
#: the navigation link to the design page (its href carries the last design query)
NAV_DESIGN = "nav-design"
NAV_METHOD = "nav-method"
#: the navigation link of each page, by path
NAV_SWEEP = "nav-sweep"
NAV_LINK = {"/": NAV_DESIGN, "/method": NAV_METHOD, "/sweep": NAV_SWEEP}
#: the design page's last query string, kept across page changes (app-wide store)
LAST_QUERY = "last-query"

# -- design page: inputs ----------------------------------------------------------------------
#: the text inputs, one per entry of ``pages._state.NUMERIC_FIELDS``
FIELD = {name: f"input-{name}" for name in (
    "m1", "m2", "k1", "k2", "c1", "tau", "pd_step", "pd_omega_max", "pi_step", "pi_omega_max",
    "speed",
)}
CENTER = "input-center"
ROAD = "input-road"
#: every state field's error line (numeric fields, centre rule and road class)
FIELD_ERROR = {name: f"{fid}-error" for name, fid in {**FIELD, "center": CENTER, "road": ROAD}.items()}
#: the omega_max fields show the automatic value they would use
FIELD_HINT = {name: f"input-{name}-hint" for name in ("pd_omega_max", "pi_omega_max")}
PRESET = "preset-paper"

# -- design page: gains -----------------------------------------------------------------------
GAIN = {name: f"gain-{name}" for name in ("kf", "kd", "kp", "ki")}
GAIN_APPLY = "gain-apply"
GAIN_ERROR = "gain-error"
BACK_TO_WGC = "gain-back-to-wgc"
#: the gains as shown in the gain inputs (so "apply" can tell which pair was edited)
SHOWN_GAINS = "shown-gains"
#: the selected gains: {"pd": None | {kf, kd, source}, "pi": None | {kp, ki, source}}
SELECTION = "selection"
URL = "design-url"
#: the URL's query when it is a navigation (not the echo of the page's own write)
NAVIGATION = "design-navigation"
#: what the plane figures on screen were drawn from (``_compute.drawn_keys``)
DRAWN = "drawn-planes"

# -- design page: outputs ---------------------------------------------------------------------
PD_GRAPH = "pd-plane"
PI_GRAPH = "pi-plane"
TIME_GRAPH = "time-responses"
PSD_GRAPH = "psd"
RMS_TABLE = "rms-table"
READOUT = "readout"
BANNER = "unstable-banner"
DESIGN_ERROR = "design-error"
DOWNLOAD_DESIGN = "download-design-button"
DOWNLOAD_BOUNDARY = "download-boundary-button"
DOWNLOAD_SIMULATION = "download-simulation-button"
DOWNLOAD = "download"

# -- design page: the optimum and the comparison of candidates (issue 8) ----------------------
OPTIMISE = "optimise-button"
OPTIMISE_CANCEL = "optimise-cancel"
OPTIMISE_PROGRESS = "optimise-progress"
#: the optimiser's last message (how long it took, or why it could not run)
OPTIMISE_STATUS = "optimise-status"
#: the last optimum: ``_compute.optimum_data`` (gains, key numbers and the inputs it is for)
OPTIMUM = "optimum"
#: what the page shows of the stored optimum (or that it belongs to other inputs)
OPTIMUM_NOTE = "optimum-note"
USE_OPTIMUM = "use-optimum"
COMPARE = "compare-button"
COMPARE_FASTEST = "compare-fastest"
COMPARE_TABLE = "compare-table"

# -- method page ------------------------------------------------------------------------------
METHOD_EQUATIONS = "method-equations"
METHOD_TABLE = "method-table"
