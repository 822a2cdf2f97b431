"""Complete-state checkpoints, written atomically (temporary file, fsync, rename).

Restarting from a checkpoint continues bit-identically: every evolving array is stored,
including the Verlet list, contact histories, reference positions and the time step. The pair
records keep only the list's used rows: the rows past its end are zeros (a rebuild starts
from fresh records), so a load pads them back to the stored capacity (CAPACITY_ATTR), which
decides when the list next grows. Large arrays are compressed (:mod:`.packed`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from .. import __version__
from ..dem.state import ALL_WALLS, N_PARAMS, Bodies, Pairs, Scene, Spheres, Walls
from ..errors import SleeperstudyError
from . import schema as S
from .packed import write_array
from .storage import writing


class CheckpointError(SleeperstudyError, RuntimeError):
    pass


# Pairs fields indexed by pair (length = capacity); the two CSR offsets are per sphere
PER_PAIR = tuple(name for name in Pairs._fields if name not in ("start", "tstart"))


def _write_tuple(group: h5py.Group, nt) -> None:
    for name in nt._fields:
        write_array(group, name, getattr(nt, name))


def _write_pairs(group: h5py.Group, pairs: Pairs) -> None:
    used = int(pairs.start[-1])
    group.attrs[S.CAPACITY_ATTR] = pairs.j.shape[0]
    for name in pairs._fields:
        data = getattr(pairs, name)
        write_array(group, name, data[:used] if name in PER_PAIR else data)


def _read_pairs(group: h5py.Group) -> Pairs:
    """The pair records, padded with zeros to the capacity they were saved with (files
    written before trimming hold every row and no capacity)."""
    pairs = _read_tuple(group, Pairs, _pair_defaults)
    cap = int(group.attrs.get(S.CAPACITY_ATTR, pairs.j.shape[0]))
    if cap == pairs.j.shape[0]:
        return pairs
    padded = {}
    for name in PER_PAIR:
        rows = getattr(pairs, name)
        full = np.zeros((cap,) + rows.shape[1:], rows.dtype)
        full[: rows.shape[0]] = rows
        padded[name] = full
    return pairs._replace(**padded)


def _read_tuple(group: h5py.Group, cls, defaults=None):
    """Every field of ``cls`` from ``group``; a field missing there (a file from an older
    version) comes from ``defaults(fields read)`` when given."""
    fields = {name: np.ascontiguousarray(group[name][()]) for name in cls._fields if name in group}
    if defaults is not None and len(fields) < len(cls._fields):
        fields = defaults(fields) | fields
    return cls(**fields)


def _wall_defaults(fields: dict) -> dict:
    """Files written before the near-wall lists: every wall tested until the next rebuild;
    before the contact damage: undamaged."""
    ns = fields["hist"].shape[0]
    return dict(
        near=np.full(ns, ALL_WALLS, np.int64), ref=fields["pos"].copy(), damage=np.zeros(fields["hist"].shape[:2])
    )


def _sphere_defaults(fields: dict) -> dict:
    """Files written before the per-sphere plastic work: none done."""
    return dict(plastic=np.zeros(fields["radius"].shape[0]))


def _pair_defaults(fields: dict) -> dict:
    """Files written before the contact damage: every contact undamaged."""
    return dict(damage=np.zeros(fields["overlap"].shape[0]))


def save_checkpoint(path: Path, scene, config_json: str, phase: str, stage: str, rng_state=None, extra=None) -> None:
    """Write ``scene`` (a dem.state.Scene) and metadata to ``path`` atomically.

    extra: {group: {name: array}} for subsystems that keep their own state.
    """
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with writing(path, tmp):
        path.parent.mkdir(parents=True, exist_ok=True)
        _write_checkpoint(tmp, scene, config_json, phase, stage, rng_state, extra)
        os.replace(tmp, path)


def _write_checkpoint(tmp: Path, scene, config_json: str, phase: str, stage: str, rng_state, extra) -> None:
    with h5py.File(tmp, "w") as f:
        f.attrs[S.SCHEMA_VERSION_ATTR] = S.SCHEMA_VERSION
        f.attrs[S.KIND_ATTR] = "checkpoint"
        f.attrs[S.SOFTWARE_ATTR] = f"sleeperstudy {__version__}"
        f.create_group(S.CONFIG).attrs[S.JSON_ATTR] = config_json
        meta = f.create_group(S.META)
        meta.attrs[S.PHASE_ATTR] = phase
        meta.attrs[S.STAGE_ATTR] = stage
        meta.attrs[S.RNG_ATTR] = json.dumps(rng_state) if rng_state is not None else ""
        _write_tuple(f.create_group(S.BODIES), scene.bodies)
        _write_tuple(f.create_group(S.SPHERES), scene.spheres)
        _write_tuple(f.create_group(S.WALLS), scene.walls)
        _write_pairs(f.create_group(S.PAIRS), scene.pairs)
        g = f.create_group(S.SCENE)
        for name in S.SCENE_ARRAYS:
            write_array(g, name, getattr(scene, name))
        eg = f.create_group(S.EXTRA)
        for gname, arrays in (extra or {}).items():
            sub = eg.create_group(gname)
            for name, arr in arrays.items():
                write_array(sub, name, arr)
        f.flush()
        os.fsync(f.id.get_vfd_handle())


def _padded_params(p: np.ndarray) -> np.ndarray:
    """Files written before the energy ledger hold 9 parameters: the ledger starts at zero."""
    out = np.zeros(max(N_PARAMS, p.size))
    out[: p.size] = p
    return out


def load_checkpoint(path: Path):
    """Return (scene, meta) where meta has config_json, phase, stage, rng_state, extra."""
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"checkpoint: {path} does not exist")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise CheckpointError(f"checkpoint: {path} is not a readable HDF5 file ({e})") from None
    with f:
        version = f.attrs.get(S.SCHEMA_VERSION_ATTR)
        if f.attrs.get(S.KIND_ATTR) != "checkpoint" or version is None:
            raise CheckpointError(f"checkpoint: {path} is not a sleeperstudy checkpoint")
        if int(version) != S.SCHEMA_VERSION:
            raise CheckpointError(
                f"checkpoint: {path} has schema version {version}; this version reads {S.SCHEMA_VERSION}"
            )
        scene = Scene(
            bodies=_read_tuple(f[S.BODIES], Bodies),
            spheres=_read_tuple(f[S.SPHERES], Spheres, _sphere_defaults),
            walls=_read_tuple(f[S.WALLS], Walls, _wall_defaults),
            pairs=_read_pairs(f[S.PAIRS]),
            mats=f[S.SCENE]["mats"][()],
            params=_padded_params(f[S.SCENE]["params"][()]),
        )
        for name in S.SCENE_ARRAYS[2:]:
            if name in f[S.SCENE]:  # files written before peak_overlap or laws keep the default (linear)
                setattr(scene, name, np.ascontiguousarray(f[S.SCENE][name][()]))
        rng = f[S.META].attrs[S.RNG_ATTR]
        extra = {g: {n: f[S.EXTRA][g][n][()] for n in f[S.EXTRA][g]} for g in f[S.EXTRA]}
        meta = dict(
            config_json=str(f[S.CONFIG].attrs[S.JSON_ATTR]),
            phase=str(f[S.META].attrs[S.PHASE_ATTR]),
            stage=str(f[S.META].attrs[S.STAGE_ATTR]),
            rng_state=json.loads(rng) if rng else None,
            extra=extra,
        )
    return scene, meta
