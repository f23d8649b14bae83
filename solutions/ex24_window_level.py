"""Exercise 24: the window/level of a CT slice

A CT slice holds attenuation (Hounsfield units, or 1/cm); a screen shows grey
values from black (0) to white (1). The radiologist's *window* (slides 9-10)
picks what to see: a width ``W`` around a level ``L`` maps the range
``[L - W/2, L + W/2]`` linearly onto ``[0, 1]``, and clips the rest::

    display = clip((value - (L - W/2)) / W, 0, 1)

so a value at or below ``L - W/2`` is black, at or above ``L + W/2`` white, and
the level itself mid-grey 0.5. Write it with the signature of
:func:`volkit.slices.window_level` (which checks its input; you may assume a
window > 0 and finite values). Show a slice with yours::

    plane = volkit.slices.slice_plane(volume, "axial", 12).image
    plt.imshow(window_level(plane, 80.0, 40.0), cmap="gray", vmin=0, vmax=1)
"""

import numpy as np

LESSON = "lessons/05_ray_marching.py"


def window_level(values, window, level):
    """The radiology window: ``clip((values - (level - window/2)) / window, 0, 1)``.

    Parameters
    ----------
    values : array_like
        Data values (finite), any shape.
    window : float
        The width of the displayed range, > 0, in data units.
    level : float
        Its centre, in data units.

    Returns
    -------
    ndarray of float64
        Display values in [0, 1], the shape of ``values``: 0 at and below ``level - window/2``, 1 at and
        above ``level + window/2``, linear in between.
    """
    x = np.asarray(values, dtype=np.float64)
    window, level = float(window), float(level)
    # BEGIN SOLUTION
    low = level - 0.5 * window
    return np.clip((x - low) / window, 0.0, 1.0)
    # END SOLUTION
