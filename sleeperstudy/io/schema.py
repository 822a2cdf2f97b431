"""Every HDF5 group, dataset and attribute name the project writes (schema version 1).

Checkpoint file (``checkpoint.h5``, written to a temporary file and renamed):
    /                    attrs SCHEMA_VERSION_ATTR, KIND_ATTR = "checkpoint", SOFTWARE_ATTR
    /config              attr JSON_ATTR: the resolved RunConfig
    /meta                attrs: PHASE_ATTR, STAGE_ATTR, RNG_ATTR (json), EXTRA_ATTR (json)
    /state/bodies/<field>, /state/spheres/<field>, /state/walls/<field>, /state/pairs/<field>
                         (pair records: the used rows only; attr CAPACITY_ATTR)
    /state/scene/<name>  for SCENE_ARRAYS (mats, params, clock, step, dt_info, rebuilds, peak_overlap,
                         laws: the contact law of each pair family)
    /state/extra/<group>/<name>   subsystem state (e.g. the sleeper) saved by its owner

Result file (``result.h5``, appended while a phase runs):
    /                    attrs SCHEMA_VERSION_ATTR, KIND_ATTR = "result"
    /series/<name>       chunked, appendable 1-D (or (n, k)) time series; "time" first
    /samples/<name>      values at the load extremes (rows appended per extreme)
    /summary             attrs: scalars of the phase summary; attr JSON_ATTR: the summary
    /static/<name>       arrays written once (e.g. deflection_x, pressure_x)
    /frames/<nnnnn>/<name>  only with ``RunConfig.frames``: the state at sampling instant n
                         (FRAME_ARRAYS below); attrs FRAME_TIME_ATTR, FRAME_LABEL_ATTR
    /frames/static/<name>   what every frame shares (the sleeper's facets, its placed nodes)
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
CAPACITY_ATTR = "capacity"  # on /state/pairs: rows the pair records had; the file holds the used ones

CONFIG = "config"
META = "meta"
STATE = "state"
BODIES = "state/bodies"
SPHERES = "state/spheres"
WALLS = "state/walls"
PAIRS = "state/pairs"
SCENE = "state/scene"
EXTRA = "state/extra"
SCENE_ARRAYS = ("mats", "params", "clock", "step", "dt_info", "rebuilds", "peak_overlap", "laws")

SERIES = "series"
SAMPLES = "samples"
SUMMARY = "summary"
STATIC = "static"
FRAMES = "frames"
FRAME_STATIC = "frames/static"
FRAME_TIME_ATTR = "time"  # [s] simulated time of the frame
FRAME_LABEL_ATTR = "label"  # the sampling instant in words: a stage name, "cycle 3 max"

CHECKPOINT_FILE = "checkpoint.h5"
RESUME_FILE = "resume.h5"  # a running phase's latest checkpoint (same layout), removed when it finishes
RESULT_FILE = "result.h5"


# What read_results returns for each phase: name -> (dims, units, long_name)
RESULT_KEYS = {
    "bed": {
        "mass": ((), "kg", "bed mass"),
        "clumps": ((), "1", "clump count"),
        "height": ((), "m", "bed height"),
        "porosity": ((), "1", "porosity over the whole bed"),
        "porosity_interior": ((), "1", "porosity in an interior sampling box"),
        "coordination": ((), "1", "mean contacts per clump"),
        "energy_balance_error": ((), "1", "energy balance residual of the bed phase / its largest term"),
        "dt": ((), "s", "time step at the end of the bed phase"),
        "peak_overlap_ratio": ((), "1", "largest overlap / radius in the bed phase"),
        # with compaction.void only (docs/hanging.md)
        "removed_by_void": ((), "1", "clumps removed to make the void"),
        "void_floor": ((), "m", "height of the void's floor"),
        "void_clumps_left": ((), "1", "clumps with any part inside the void after preparation"),
    },
    "load": {
        "time": (("t",), "s", "time since the start of cyclic loading"),
        "contacts": (("t",), "1", "sleeper-ballast contacts"),
        "load_left": (("t",), "N", "left railhead force"),
        "load_right": (("t",), "N", "right railhead force"),
        "sleeper_kinetic": (("t",), "J", "sleeper kinetic energy"),
        "sample_time": (("sample",), "s", "time of each load extreme"),
        "sample_cycle": (("sample",), "1", "load cycle of each extreme"),
        "sample_is_max": (("sample",), "1", "1 at a maximum, 0 at a minimum"),
        "sample_contacts": (("sample",), "1", "sleeper-ballast contacts at each extreme"),
        "sample_contacts_loaded": (("sample",), "1", "sleeper-ballast contacts with a compressive normal force"),
        "sample_contact_stones": (("sample",), "1", "stones (clumps) touching the sleeper"),
        "deflection_x": (("x",), "m", "position along the sleeper"),
        "deflection_z": (("sample", "x"), "m", "sleeper bottom height"),
        "pressure_x": (("bin",), "m", "pressure bin centre"),
        "pressure": (("sample", "bin"), "Pa", "contact pressure under the sleeper"),
        "floor_x": (("fx",), "m", "floor pressure bin centre along the box"),
        "floor_pressure": (("sample", "fx"), "Pa", "pressure of the ballast on the box floor"),
        "settlement_left": (("sample",), "m", "settlement under the left railhead"),
        "settlement_right": (("sample",), "m", "settlement under the right railhead"),
        "force_contacts": (("sample",), "N", "sum of vertical sleeper-ballast contact forces"),
        "force_applied": (("sample",), "N", "railhead loads plus sleeper weight"),
        "contact_area_fraction": (("sample",), "1", "fraction of the bottom face in contact"),
        "sample_work_loads": (("sample",), "J", "work of the railhead loads since the start of the loading"),
        "sample_dissipated": (("sample",), "J", "energy dissipated since the start of the loading"),
        "sample_elastic": (("sample",), "J", "elastic energy of contacts and sleeper links"),
        "sample_kinetic": (("sample",), "J", "kinetic energy of all bodies"),
        # a turnout bearer (placement.rail_seats) and a hanging sleeper (a gap range), docs/hanging.md
        "seat_x": (("seat",), "m", "rail seat position along the sleeper"),
        "settlement_seats": (("sample", "seat"), "m", "settlement under each rail seat"),
        "gap": (("t",), "m", "smallest gap under the sleeper over the gap range"),
        "gap_min": (("sample",), "m", "smallest gap under the sleeper over the gap range"),
        "gap_mean": (("sample",), "m", "mean gap under the sleeper over the gap range"),
        "gap_force": (("sample",), "N", "vertical sleeper-ballast contact force over the gap range"),
        "gap_contacts": (("sample",), "1", "sleeper-ballast contacts over the gap range"),
        "plastic_x": (("px",), "m", "plastic work map: bin centre along the box"),
        "plastic_z": (("pz",), "m", "plastic work map: bin centre above the floor"),
        "plastic_map": (("pz", "px"), "J", "plastic work of the load phase at the contacts of each bin's spheres"),
        "plastic_work": ((), "J", "plastic work of the load phase (CDM)"),
        "wall_time": ((), "s", "wall time of the load phase"),
        "energy_balance_error": ((), "1", "energy balance residual of the load phase / its largest term"),
        "dt": ((), "s", "time step at the end of the load phase"),
        "peak_overlap_ratio": ((), "1", "largest overlap / radius in the load phase"),
    },
    # the single-sleeper push test (docs/lateral.md): one /samples row per push record
    "lateral": {
        "push_time": (("push",), "s", "time since the start of the push"),
        "push_displacement": (("push",), "m", "displacement of the driven end face along +x"),
        "push_force": (("push",), "N", "force of the drive on the sleeper along +x"),
        "resistance": (("push",), "N", "resistance of the ballast: minus the sum of x contact forces on the sleeper"),
        "resistance_base": (("push",), "N", "resistance of the contacts with a vertical normal (base)"),
        "resistance_crib": (("push",), "N", "resistance of the contacts on the long side faces (crib)"),
        "resistance_shoulder": (("push",), "N", "resistance of the contacts on the end faces (shoulder)"),
        "contacts_base": (("push",), "1", "sleeper-ballast contacts with a vertical normal"),
        "contacts_crib": (("push",), "1", "sleeper-ballast contacts on the long side faces"),
        "contacts_shoulder": (("push",), "1", "sleeper-ballast contacts on the end faces"),
        "sleeper_z": (("push",), "m", "mean height of the sleeper nodes"),
        "resistance_at": ((), "N", "push force at lateral.resistance_at (default 2 mm)"),
        "push_force_peak": ((), "N", "largest push force over the travel"),
        "share_base": ((), "1", "base share of the resistance at lateral.resistance_at"),
        "share_crib": ((), "1", "crib share of the resistance at lateral.resistance_at"),
        "share_shoulder": ((), "1", "shoulder share of the resistance at lateral.resistance_at"),
        "force_balance_offset": ((), "1", "(push force - contact resistance) / push force, second half of the travel"),
        "wall_time": ((), "s", "wall time of the lateral phase"),
        "energy_balance_error": ((), "1", "energy balance residual of the lateral phase / its largest term"),
        "dt": ((), "s", "time step at the end of the lateral phase"),
        "peak_overlap_ratio": ((), "1", "largest overlap / radius in the lateral phase"),
    },
}

# Keys present only where a run asks for them (the rest are in every run of their phase):
# a void (compaction.void), rail seats (placement.rail_seats), a gap range (docs/hanging.md)
OPTIONAL_KEYS = {
    "bed": ("removed_by_void", "void_floor", "void_clumps_left"),
    "load": ("seat_x", "settlement_seats", "gap", "gap_min", "gap_mean", "gap_force", "gap_contacts"),
}


# What a stored frame holds (``/frames/<nnnnn>/<name>``): name -> (shape, units, meaning). The
# ballast arrays are in every frame, the sleeper arrays where the phase has a sleeper. Contacts
# are those of the last step (overlap > 0), each once.
FRAME_ARRAYS = {
    "sphere_pos": ("(ns, 3)", "m", "sphere centres"),
    "sphere_radius": ("(ns,)", "m", "sphere radii"),
    "sphere_body": ("(ns,)", "1", "body (clump) of each sphere"),
    "body_pos": ("(nb, 3)", "m", "body centres of mass (clumps, then sleeper nodes)"),
    "body_quat": ("(nb, 4)", "1", "body orientation (w, x, y, z), body -> world"),
    "body_vel": ("(nb, 3)", "m/s", "body velocity (leapfrog half step)"),
    "body_omega": ("(nb, 3)", "rad/s", "body angular velocity, world frame"),
    "pair_spheres": ("(np, 2)", "1", "sphere-sphere contacts: spheres i < j"),
    "pair_force": ("(np, 3)", "N", "contact force on sphere i (j gets minus)"),
    "pair_overlap": ("(np,)", "m", "overlap of each sphere-sphere contact"),
    "wall_contact": ("(nwc, 2)", "1", "sphere-wall contacts: sphere, wall"),
    "wall_contact_force": ("(nwc, 3)", "N", "force of the wall on the sphere"),
    "wall_contact_overlap": ("(nwc,)", "m", "radius minus the centre's distance to the wall plane"),
    "wall_pos": ("(nw, 3)", "m", "a point on each wall plane (its centre)"),
    "wall_normal": ("(nw, 3)", "1", "wall normal, into the region of the spheres"),
    "wall_u": ("(nw, 3)", "1", "first in-plane axis of each wall (the second is normal x u)"),
    "wall_half": ("(nw, 2)", "m", "half extents along u and normal x u"),
    "wall_active": ("(nw,)", "1", "1 where the wall takes part (the compaction plate only while compacting)"),
    "sleeper_contact_sphere": ("(nsc,)", "1", "sphere of each sphere-sleeper contact"),
    "sleeper_contact_point": ("(nsc, 3)", "m", "contact point on the sleeper surface"),
    "sleeper_contact_force": ("(nsc, 3)", "N", "force of the sphere on the sleeper"),
    "sleeper_contact_normal": ("(nsc, 3)", "1", "contact normal, sphere -> sleeper"),
    "sleeper_contact_overlap": ("(nsc,)", "m", "overlap of each sphere-sleeper contact"),
    "facet_pressure": ("(nf,)", "Pa", "normal contact force on each sleeper facet over its area"),
}
# What every frame of a run shares (``/frames/static/<name>``)
FRAME_STATIC_ARRAYS = {
    "node_body": ("(nn,)", "1", "body of each sleeper node"),
    "facets": ("(nf, 3)", "1", "sleeper facet triangles (node ids)"),
    # the reference of the displacements: the start of the loading; in a placement run, as inserted
    "node_pos_placed": ("(nn, 3)", "m", "sleeper node centres in the placed state"),
}
