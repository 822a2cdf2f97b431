"""The W shape of a sleeper's bottom profile, as numbers (thesis sec. 4.1.2, figures 29-30).

A flexible sleeper loaded at its two railheads bends into a W: the railheads lowest, the
centre and both ends higher. From one profile z(x) (bottom height per station):

- ``centre_rise`` = z(centre) - z(railheads): > 0 when the centre stands above the railheads
  (< 0: the middle sags below the railheads, a U: the sleeper rests on its rail seats);
- ``end_rise`` = mean z of the two end stations - z(railheads): > 0 when the ends lift;
- ``tilt`` = z(right railhead) - z(left railhead) (the slope the thesis sees along the sleeper);
- ``is_w``: both rises > 0.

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
        return dict(centre_rise=nan, end_rise=nan, tilt=nan, is_w=False)
    z_l = float(np.interp(x_left, x, z))
    z_r = float(np.interp(x_right, x, z))
    z_rail = 0.5 * (z_l + z_r)
    centre = float(np.interp(0.5 * (x_left + x_right), x, z)) - z_rail
    ends = 0.5 * (float(z[0]) + float(z[-1])) - z_rail
    return dict(centre_rise=centre, end_rise=ends, tilt=z_r - z_l, is_w=bool(centre > 0.0 and ends > 0.0))
