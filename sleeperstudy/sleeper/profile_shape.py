"""The W shape of a sleeper's bottom profile, as numbers (thesis sec. 4.1.2, figures 29-30).

A flexible sleeper loaded at its two railheads bends into a W: the railheads lowest, the
centre and both ends higher. From one profile z(x) (bottom height per station):

- ``centre_rise`` = z(centre) - z(railheads): > 0 when the centre stands above the railheads
  (< 0: the middle sags below the railheads, a U: the sleeper rests on its rail seats);
- ``end_rise`` = mean z of the two end stations - z(railheads): > 0 when the ends lift;
- ``tilt`` = z(right railhead) - z(left railhead) (the slope the thesis sees along the sleeper);
- ``is_w``: both rises > 0;
- ``is_arch``: the centre above the railheads and the ends below them: bent the other way
  from a W, as a sleeper bearing on its centre (centre-bound) bends under its rail loads.

Against the chord through the railheads a tilted sleeper can look like a W when it is not one,
so each side is also measured against its own railhead (absolute profile):
``left_end_rise`` = z(first station) - z(left railhead), ``right_end_rise`` likewise,
``centre_over_left`` / ``centre_over_right`` = z(centre) - z(that railhead); ``is_w_absolute``:
all four > 0 (the centre above both railheads and each end above its own).

z(railheads) is the mean of the profile interpolated linearly at the two railhead x; the
centre is midway between them. Pure numpy: the load summary and the report share it.
"""

from __future__ import annotations

import numpy as np


def w_shape(x: np.ndarray, z: np.ndarray, x_left: float, x_right: float) -> dict[str, float]:
    """Shape numbers [m] of one profile; ``x`` increasing, ``x_left < x_right`` railhead x."""
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.size < 3 or not (np.isfinite(x).all() and np.isfinite(z).all()):
        nan = float("nan")
        return dict(centre_rise=nan, end_rise=nan, tilt=nan, is_w=False, is_arch=False, left_end_rise=nan,
                    right_end_rise=nan, centre_over_left=nan, centre_over_right=nan, is_w_absolute=False)  # fmt: skip
    z_l = float(np.interp(x_left, x, z))
    z_r = float(np.interp(x_right, x, z))
    z_rail = 0.5 * (z_l + z_r)
    z_c = float(np.interp(0.5 * (x_left + x_right), x, z))
    centre = z_c - z_rail
    ends = 0.5 * (float(z[0]) + float(z[-1])) - z_rail
    sides = dict(left_end_rise=float(z[0]) - z_l, right_end_rise=float(z[-1]) - z_r,
                 centre_over_left=z_c - z_l, centre_over_right=z_c - z_r)  # fmt: skip
    return dict(centre_rise=centre, end_rise=ends, tilt=z_r - z_l, is_w=bool(centre > 0.0 and ends > 0.0),
                is_arch=bool(centre > 0.0 and ends < 0.0), **sides,
                is_w_absolute=bool(all(v > 0.0 for v in sides.values())))  # fmt: skip
