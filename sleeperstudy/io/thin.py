"""A run's result file with its frames cut down to the sleeper's contacts (results archives).

A load stored with ``frames = true`` is about 70 MB at thesis scale, nearly all of it the
ballast in every frame. What the report reads after the run -- the series, the samples, the
summary, the static arrays, and from the frames only the sleeper's contacts (pressure in other
bins, report.rebin) -- is well under a megabyte. :func:`copy_thinned` writes that part.
"""

from __future__ import annotations

from pathlib import Path

import h5py

from . import schema as S
from .storage import writing

# what an archived frame keeps: the sleeper's side of every contact (report.rebin reads these)
KEPT_FRAME_ARRAYS = tuple(name for name in S.FRAME_ARRAYS if name.startswith("sleeper_")) + ("facet_pressure",)


def copy_thinned(src: Path | str, dst: Path | str) -> None:
    """Copy ``src`` (a ``result.h5``) to ``dst``: every group whole but ``/frames``, whose
    frames keep their time, label and :data:`KEPT_FRAME_ARRAYS` (``/frames/static`` whole).
    Written to a temporary file and renamed."""
    src, dst = Path(src), Path(dst)
    tmp = dst.with_name(f".{dst.name}.tmp")
    with writing(dst, tmp):
        with h5py.File(src, "r") as fin, h5py.File(tmp, "w") as fout:
            fout.attrs.update(dict(fin.attrs))
            for name in fin:
                if name != S.FRAMES:
                    fin.copy(fin[name], fout, name=name)
            if S.FRAMES in fin:
                frames = fout.create_group(S.FRAMES)
                for name, group in fin[S.FRAMES].items():
                    if not name.isdigit():  # /frames/static
                        fin.copy(group, frames, name=name)
                        continue
                    kept = frames.create_group(name)
                    kept.attrs.update(dict(group.attrs))
                    for array in KEPT_FRAME_ARRAYS:
                        if array in group:
                            fin.copy(group[array], kept, name=array)
        tmp.replace(dst)
