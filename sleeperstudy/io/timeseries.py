"""Chunked, appendable HDF5 time series (one writer per result file group)."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from . import schema as S
from .storage import writing


def open_result(path: Path) -> h5py.File:
    """The result file for appending, created with its schema attributes if new."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    f = h5py.File(path, "a")
    if S.KIND_ATTR not in f.attrs:
        f.attrs[S.SCHEMA_VERSION_ATTR] = S.SCHEMA_VERSION
        f.attrs[S.KIND_ATTR] = "result"
    return f


def append_rows(path: Path, group: str, rows: dict[str, np.ndarray]) -> None:
    """Append rows (same count for every name) to ``/group/<name>``, creating the datasets.

    Each dataset is chunked and unlimited along its first axis; rows may be scalars or
    fixed-size vectors (then the dataset is (n, k)).
    """
    with writing(path), open_result(path) as f:
        g = f.require_group(group)
        for name, value in rows.items():
            arr = np.asarray(value)
            if arr.ndim == 0:
                arr = arr[None]
            if name not in g:
                shape = (0,) + arr.shape[1:]
                chunk = (max(1, 4096 // max(1, int(np.prod(arr.shape[1:])))),) + arr.shape[1:]
                g.create_dataset(name, shape=shape, maxshape=(None,) + arr.shape[1:], chunks=chunk, dtype=arr.dtype)
            d = g[name]
            n = d.shape[0]
            d.resize(n + arr.shape[0], axis=0)
            d[n:] = arr


def truncate_after(path: Path, group: str, time_name: str, t: float) -> None:
    """Drop rows with ``time_name`` > t (a resumed run re-writes what followed its checkpoint)."""
    path = Path(path)
    if not path.exists():
        return
    with h5py.File(path, "a") as f:
        if group not in f or time_name not in f[group]:
            return
        g = f[group]
        keep = int(np.searchsorted(g[time_name][()], t, side="right"))
        for name in g:
            if g[name].shape[0] > keep:
                g[name].resize(keep, axis=0)


def truncate_rows(path: Path, group: str, n: int) -> None:
    """Keep the first ``n`` rows of every dataset in ``/group``."""
    path = Path(path)
    if not path.exists():
        return
    with h5py.File(path, "a") as f:
        if group not in f:
            return
        for name in f[group]:
            if f[group][name].shape[0] > n:
                f[group][name].resize(n, axis=0)


def write_static(path: Path, arrays: dict[str, np.ndarray]) -> None:
    with writing(path), open_result(path) as f:
        g = f.require_group(S.STATIC)
        for name, arr in arrays.items():
            if name in g:
                del g[name]
            g.create_dataset(name, data=np.asarray(arr))


def write_summary(path: Path, summary: dict) -> None:
    with writing(path), open_result(path) as f:
        g = f.require_group(S.SUMMARY)
        g.attrs[S.JSON_ATTR] = json.dumps(summary)
        for k, v in summary.items():
            if isinstance(v, (int, float, str, bool)):
                g.attrs[k] = v


def read_group(path: Path, group: str) -> dict[str, np.ndarray]:
    with h5py.File(path, "r") as f:
        if group not in f:
            return {}
        return {name: f[group][name][()] for name in f[group]}


def read_summary(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        if S.SUMMARY not in f:
            return {}
        return json.loads(f[S.SUMMARY].attrs[S.JSON_ATTR])
