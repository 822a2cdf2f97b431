"""How the large arrays of checkpoints and frames are written: gzip level 1 with byte shuffle.

State arrays are float64 positions, velocities and contact records whose high bytes repeat
from row to row, and wall records that are mostly zero; shuffled and deflated they take about
a third of their size (a thesis bed's checkpoint: 20 MB of used records -> 7 MB, written in
0.2 s; docs/benchmarks.md "Checkpoint size"). Level 1 costs little more time than no
compression; higher levels gain under 2 %. Compression never changes a value.
"""

from __future__ import annotations

import h5py
import numpy as np

COMPRESSION = dict(compression="gzip", compression_opts=1, shuffle=True)
# below this many elements the chunk index outweighs what compression saves
MIN_ELEMENTS = 1024


def write_array(group: h5py.Group, name: str, data) -> h5py.Dataset:
    """``group[name] = data``, compressed when the array is large enough to gain."""
    data = np.asarray(data)
    options = COMPRESSION if data.size >= MIN_ELEMENTS else {}
    return group.create_dataset(name, data=data, **options)
