"""The one place that sets numba's jit flags (docs/architecture.md, "Kernels": no inline flags elsewhere).

``cache=True`` keeps compiled kernels on disk between processes.
``error_model="numpy"`` drops Python's zero-division checks from hot loops.
No fastmath: the instability checks rely on NaN and Inf behaving as IEEE says, and
bit-identical restarts rely on a fixed operation order.
"""

import hashlib
import os
import types
from pathlib import Path

import numba


def source_digest(root: Path) -> str:
    """16 hex digits of the sha256 over every ``*.py`` below ``root`` (subpackages too: a
    callee may live in any of them), names and contents, in a fixed order."""
    digest = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        digest.update(f.relative_to(root).as_posix().encode())
        digest.update(f.read_bytes())
    return digest.hexdigest()[:16]


def _source_keyed_cache_dir() -> None:
    """Point numba's on-disk cache at a folder keyed by the hash of every kernel source.

    numba's own invalidation looks only at the timestamp of a kernel's own file, so a
    kernel whose callee changed (an edit, or an upgrade of sleeperstudy) would load stale
    machine code. A user-set NUMBA_CACHE_DIR is respected.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "sleeperstudy" / "numba"
    target = base / source_digest(Path(__file__).resolve().parent)
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError:
        return  # unwritable home: numba falls back to __pycache__
    # in the environment, not only numba.config: numba re-reads its config from the environment
    # whenever a NUMBA_ variable changes (a pool worker setting NUMBA_NUM_THREADS), which would
    # put the cache back next to the sources; child processes run the same sources
    os.environ["NUMBA_CACHE_DIR"] = str(target)
    numba.config.CACHE_DIR = str(target)


_source_keyed_cache_dir()

# LLVM's cost model for AMD Zen 3 judges the gathers of the batched pair law dear and leaves its
# loop scalar; Intel Skylake's vectorises it (AVX2), here with the host's own instruction set,
# so nothing the CPU lacks is emitted and, with no fastmath, every result keeps its bits (a
# vector lane rounds as the scalar does). Measured on an AMD EPYC (Zen 3), the bench bed on one
# thread: 185-194 -> 153-158 ns per sphere-step, the same state after 300 steps bit for bit
# (docs/benchmarks.md). Other CPUs keep their own model; a user's NUMBA_CPU_NAME or
# NUMBA_CPU_FEATURES wins.
COST_MODEL = {"znver3": "skylake"}


def _choose_cost_model() -> None:
    if "NUMBA_CPU_NAME" in os.environ or "NUMBA_CPU_FEATURES" in os.environ:
        return
    from llvmlite import binding

    model = COST_MODEL.get(binding.get_host_cpu_name())
    if model is None:
        return
    features = binding.get_host_cpu_features().flatten()
    # in the environment (as the cache folder above); read when the first kernel is declared
    os.environ.update(NUMBA_CPU_NAME=model, NUMBA_CPU_FEATURES=features)
    numba.config.CPU_NAME, numba.config.CPU_FEATURES = model, features


_choose_cost_model()
numba.core.config.reload_config()  # numba's snapshot of the environment now holds both

# The threading layer, chosen by measurement (docs/benchmarks.md, "Threading layer"): OpenMP,
# its idle threads spinning for a short while only (GOMP_SPINCOUNT 10000, a few microseconds:
# enough to bridge the serial gaps inside a step), then sleeping. Bench bed, 2 threads: 7 %
# below OpenMP's default spinning on an idle machine, 1.4x its rate when another process holds
# a core (spinning threads then steal the core from the thread that has work). TBB comes next
# (as robust, rarely installed), numba's workqueue last (slowest on two threads). A user's
# NUMBA_THREADING_LAYER, NUMBA_THREADING_LAYER_PRIORITY, OMP_WAIT_POLICY or GOMP_SPINCOUNT wins.
THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]
OMP_SPIN = {"OMP_WAIT_POLICY": "ACTIVE", "GOMP_SPINCOUNT": "10000"}


def _prefer_threading_layer() -> None:
    if not any(os.environ.get(k) for k in OMP_SPIN):  # read when numba starts its OpenMP pool
        os.environ.update(OMP_SPIN)
    if os.environ.get("NUMBA_THREADING_LAYER") or os.environ.get("NUMBA_THREADING_LAYER_PRIORITY"):
        return
    numba.config.THREADING_LAYER_PRIORITY = list(THREADING_LAYER_PRIORITY)


_prefer_threading_layer()


def threading_info() -> dict:
    """The numba threading layer in use (or the one that will be chosen) and the thread count."""
    try:
        layer = numba.threading_layer()
    except ValueError:  # no parallel kernel has run yet
        layer = numba.config.THREADING_LAYER
        if layer == "default":
            layer = "first available of " + ",".join(numba.config.THREADING_LAYER_PRIORITY)
    return {"threading_layer": layer, "threads": numba.get_num_threads(),
            "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY", ""),
            "gomp_spincount": os.environ.get("GOMP_SPINCOUNT", "")}  # fmt: skip


_FLAGS = {"cache": True, "error_model": "numpy", "nogil": True}

prange = numba.prange


def jit(fn):
    """Serial kernel."""
    return numba.njit(**_FLAGS)(fn)


class _UnaliasedArrays(numba.core.compiler.CompilerBase):
    """numba's nopython pipeline with its ``noalias`` flag set: LLVM is told that no two array
    arguments share memory, so it may vectorise a loop that gathers from some arrays and stores
    into another (without the promise it cannot check the overlap of a gather at run time and
    leaves the loop scalar)."""

    def define_pipelines(self):
        self.state.flags.noalias = True
        pm = numba.core.compiler.DefaultPassBuilder.define_nopython_pipeline(self.state)
        pm.finalize()
        return [pm]


def jit_unaliased(fn):
    """Serial kernel none of whose written arrays shares memory with another argument (arrays
    that are only read may overlap): the caller guarantees it, numba cannot check it, and in
    return LLVM may vectorise gathers."""
    return numba.njit(pipeline_class=_UnaliasedArrays, **_FLAGS)(fn)


def inlined(fn):
    """Serial kernel that numba inlines into its callers' code (a loop LLVM is to vectorise
    must not call out)."""
    return numba.njit(inline="always", **_FLAGS)(fn)


@inlined
def folded(q, n):
    """The block that iteration q of a ``prange`` over n blocks works on: 0, n-1, 1, n-2, ...
    numba hands each thread a contiguous range of iterations, so folded each thread gets two
    ranges from opposite ends of the spatially sorted scene, and a density gradient along the
    sort order (a bed is denser at its floor than at its top: 56 % of the bench bed's listed
    pairs lie in its lower half) is shared evenly. Results do not change: every block's
    ledger is summed in block order after the loop."""
    h = q // 2
    return h if q % 2 == 0 else n - 1 - h


def pjit(fn):
    """Parallel kernel: its ``prange`` loops are owner-computes (no shared writes)."""
    return numba.njit(parallel=True, **_FLAGS)(fn)


def _renamed(fn, suffix: str):
    """A copy of ``fn`` under the name ``<name><suffix>``: numba's on-disk cache keys an entry by
    the function's qualified name, line and bytecode but not by its flags, so a parallel and a
    serial compilation of one function would share (and load) one entry."""
    code = fn.__code__.replace(co_name=fn.__name__ + suffix, co_qualname=fn.__qualname__ + suffix)
    twin = types.FunctionType(code, fn.__globals__, code.co_name, fn.__defaults__, fn.__closure__)
    twin.__doc__ = fn.__doc__
    return twin


def specialised(fn, suffix: str, **constants):
    """A copy of ``fn`` named ``<name><suffix>`` whose module globals ``constants`` are
    replaced: numba freezes a global at compile time, so a ``False`` flag compiles its branch
    away (a traversal without the Hertzian laws' code, docs/architecture.md "Kernels"). Other
    globals are those of ``fn``'s module now (call it at the end of the module)."""
    missing = [k for k in constants if k not in fn.__globals__]
    if missing:
        raise NameError(f"specialised({fn.__name__}): no global {missing} to replace")
    scope = dict(fn.__globals__)
    scope.update(constants)
    twin = _renamed(fn, suffix)
    return types.FunctionType(twin.__code__, scope, twin.__name__, fn.__defaults__, fn.__closure__)


def loop_twins(fn, suffix: str, parallel: dict, serial: dict):
    """Two step loops made from ``fn`` with its stage kernels rebound: (the loop that runs
    ``parallel``'s kernels or ``serial``'s, as ``fn`` does, and the serial-only loop, whose
    parallel names are bound to the serial kernels as well, so it names no parallel kernel at
    all). ``serial`` maps the loop's ``<name>_serial`` globals, ``parallel`` their ``<name>``s."""
    both = jit(specialised(fn, suffix, **parallel, **serial))
    only = {k.removesuffix("_serial"): v for k, v in serial.items()}
    return both, jit(specialised(fn, "_serial_only" + suffix, **only, **serial))


def dual(fn):
    """(parallel, serial) compilations of one kernel. Small systems run the serial one:
    a parallel region per stage and step costs more than it saves below a few thousand
    items, and far more when the cores are shared with other processes. The serial twin is
    compiled (and cached) under its own name, so it never loads the parallel machine code."""
    return pjit(fn), jit(_renamed(fn, "_serial"))


# below this many items a kernel called from Python runs its serial twin (scene.engine's
# PARALLEL_MIN_SPHERES for the step kernels is this same number)
AUTO_MIN_ITEMS = 4000

# rows (spheres, bodies) per owner-computes block of the step kernels: each block unpacks
# its namedtuple fields once, and the ledger is summed in block order
BLOCK = 256


def _items(args) -> int:
    for a in args:
        if hasattr(a, "_fields"):
            a = getattr(a, a._fields[0])
        if hasattr(a, "shape") and len(a.shape) > 0:
            return a.shape[0]
    return 0


class _Auto:
    """A kernel called from Python that runs parallel only when it pays (see ``dual``)."""

    def __init__(self, fn):
        self.parallel, self.serial = dual(fn)
        self.__doc__ = fn.__doc__
        self.__name__ = fn.__name__
        self.py_func = fn

    def __call__(self, *args):
        if numba.get_num_threads() > 1 and _items(args) >= AUTO_MIN_ITEMS:
            return self.parallel(*args)
        return self.serial(*args)


def auto(fn):
    """Decorator for parallel kernels called from Python (not from other kernels)."""
    return _Auto(fn)


def set_threads(n: int | None) -> int:
    """Set the numba thread count (``None`` keeps NUMBA_NUM_THREADS); returns it."""
    if n is not None:
        numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
    return numba.get_num_threads()
