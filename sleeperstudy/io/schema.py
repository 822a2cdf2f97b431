"""Every HDF5 group, dataset and attribute name the project writes (schema version 1).

Checkpoint file (``checkpoint.h5``, written to a temporary file and renamed):
    /                    attrs SCHEMA_VERSION_ATTR, KIND_ATTR = "checkpoint", SOFTWARE_ATTR
    /config              attr JSON_ATTR: the resolved RunConfig
    /meta                attrs: PHASE_ATTR, STAGE_ATTR, RNG_ATTR (json), EXTRA_ATTR (json)
    /state/bodies/<field>, /state/spheres/<field>, /state/walls/<field>, /state/pairs/<field>
    /state/scene/<name>  for SCENE_ARRAYS (mats, params, clock, step, dt_info, rebuilds)
    /state/extra/<group>/<name>   subsystem state (e.g. the sleeper) saved by its owner

Result file (``result.h5``, appended while a phase runs):
    /                    attrs SCHEMA_VERSION_ATTR, KIND_ATTR = "result"
    /series/<name>       chunked, appendable 1-D (or (n, k)) time series; "time" first
    /samples/<name>      values at the load extremes (rows appended per extreme)
    /summary             attrs: scalars of the phase summary; attr JSON_ATTR: the summary
    /static/<name>       arrays written once (e.g. deflection_x, pressure_x)
"""

SCHEMA_VERSION = 1

SCHEMA_VERSION_ATTR = "schema_version"
KIND_ATTR = "kind"
SOFTWARE_ATTR = "software"
JSON_ATTR = "json"
PHASE_ATTR = "phase"
STAGE_ATTR = "stage"
RNG_ATTR = "rng_state"
EXTRA_ATTR = "extra"

CONFIG = "config"
META = "meta"
STATE = "state"
BODIES = "state/bodies"
SPHERES = "state/spheres"
WALLS = "state/walls"
PAIRS = "state/pairs"
SCENE = "state/scene"
EXTRA = "state/extra"
SCENE_ARRAYS = ("mats", "params", "clock", "step", "dt_info", "rebuilds", "peak_overlap")

SERIES = "series"
SAMPLES = "samples"
SUMMARY = "summary"
STATIC = "static"

CHECKPOINT_FILE = "checkpoint.h5"
RESULT_FILE = "result.h5"
