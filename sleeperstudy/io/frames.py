"""Frames: the whole state at a run's sampling instants, in ``result.h5`` ``/frames``.

Written only when ``RunConfig.frames`` is on (the protocols call :func:`write_frame` at each
load extreme and each stage end), so default result files are unchanged. One group per frame,
``/frames/<nnnnn>``, holds the arrays of ``schema.FRAME_ARRAYS``; writing a frame replaces a
group of the same number, so a resumed run that redoes an instant leaves one frame for it.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from ..errors import ResultsError
from . import schema as S
from .packed import write_array
from .storage import writing
from .timeseries import open_result


def frame_group(index: int) -> str:
    return f"{S.FRAMES}/{index:05d}"


def _check_names(arrays: dict, allowed: dict) -> None:
    unknown = sorted(set(arrays) - set(allowed))
    if unknown:  # a misspelt name would silently be a new, undocumented dataset
        raise KeyError(f"frames: {', '.join(unknown)} not named in io.schema")


def write_frame(path: Path, index: int, time: float, label: str, arrays: dict[str, np.ndarray]) -> None:
    """Store frame ``index`` (replacing an earlier one of that number)."""
    _check_names(arrays, S.FRAME_ARRAYS)
    with writing(path), open_result(path) as f:
        name = frame_group(index)
        if name in f:
            del f[name]
        g = f.create_group(name)
        g.attrs[S.FRAME_TIME_ATTR] = float(time)
        g.attrs[S.FRAME_LABEL_ATTR] = label
        for key, value in arrays.items():
            write_array(g, key, value)


def write_frame_static(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Store what every frame shares (replacing what was there)."""
    _check_names(arrays, S.FRAME_STATIC_ARRAYS)
    with writing(path), open_result(path) as f:
        g = f.require_group(S.FRAME_STATIC)
        for key, value in arrays.items():
            if key in g:
                del g[key]
            write_array(g, key, value)


def _frame_numbers(path: Path, keep=lambda group: True) -> list[int]:
    """Numbers of the stored frames whose group passes ``keep``, ascending."""
    path = Path(path)
    if not path.exists():
        return []
    with h5py.File(path, "r") as f:
        if S.FRAMES not in f:
            return []
        return sorted(int(k) for k, g in f[S.FRAMES].items() if k.isdigit() and keep(g))


def frame_indices(path: Path) -> list[int]:
    """Numbers of the stored frames, ascending (empty without frames)."""
    return _frame_numbers(path)


def cut_frame_indices(path: Path) -> list[int]:
    """Numbers of the stored frames whose ballast was cut (io/thin.py: a run carried between
    machines unfinished keeps only the sleeper's part of the frames it had then)."""
    return _frame_numbers(path, keep=lambda group: "sphere_radius" not in group)


def read_frame(path: Path, index: int, names=None) -> tuple[dict[str, np.ndarray], float, str]:
    """(arrays, time [s], label) of frame ``index``; ``names``: only those arrays (the sleeper's
    few kilobytes of a thesis frame instead of its megabytes of ballast)."""
    with h5py.File(path, "r") as f:
        name = frame_group(index)
        if name not in f:
            raise ResultsError(f"frames: {path} has no frame {index}")
        g = f[name]
        arrays = {k: g[k][()] for k in g if names is None or k in names}
        return arrays, float(g.attrs[S.FRAME_TIME_ATTR]), str(g.attrs[S.FRAME_LABEL_ATTR])


def read_frame_static(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path, "r") as f:
        if S.FRAME_STATIC not in f:
            return {}
        g = f[S.FRAME_STATIC]
        return {k: g[k][()] for k in g}


def truncate_frames(path: Path, n: int) -> None:
    """Keep frames 0..n-1 (a resumed run redoes the instants after its checkpoint)."""
    path = Path(path)
    if not path.exists():
        return
    with h5py.File(path, "a") as f:
        if S.FRAMES not in f:
            return
        for k in [k for k in f[S.FRAMES] if k.isdigit() and int(k) >= n]:
            del f[S.FRAMES][k]
