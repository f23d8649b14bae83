"""Exercise 13: grid traversal with the 3D DDA

List the cells of a regular grid that a ray passes through, in order, with
the signature of :func:`volkit.accel.dda` (Amanatides and Woo, 1987). The
brick-wise marcher :func:`volkit.accel.march_bricks` walks its bricks with it.
"""

import numpy as np

LESSON = "lessons/10_acceleration.py"


def dda(origin, direction, lower, cell, dims, t_enter, t_exit):
    """Cells visited by the ray ``origin + t direction`` for t in [t_enter, t_exit].

    Parameters
    ----------
    origin, direction : (3,)
    lower : (3,) corner of cell (0, 0, 0); cell : (3,) cell size; dims : 3 ints (cells per axis)
    t_enter, t_exit : the part of the ray inside the grid

    Returns
    -------
    cells : (n, 3) int array, in the order the ray visits them
    t0, t1 : (n,) where the ray enters and leaves each cell (t0[0] = t_enter,
        t1[-1] = t_exit, t0[i + 1] = t1[i])

    Notes
    -----
    Start in the cell containing ``origin + t_enter direction`` (clipped to the
    grid). Per axis: ``step`` = sign of the direction, ``t_max`` = ray parameter
    of the next boundary on that axis, ``t_delta`` = parameter distance between
    two boundaries (``inf`` for a zero component). Repeatedly leave through the
    axis with the smallest ``t_max``.
    """
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    lower = np.asarray(lower, dtype=np.float64)
    cell = np.asarray(cell, dtype=np.float64)
    dims = np.asarray(dims, dtype=np.int64)
    cells, t0s, t1s = [], [], []
    # BEGIN SOLUTION
    t, t_exit = float(t_enter), float(t_exit)
    if t_exit > t:
        idx = np.clip(np.floor((o + t * d - lower) / cell).astype(np.int64), 0, dims - 1)
        step = np.sign(d).astype(np.int64)
        nonzero = d != 0
        safe = np.where(nonzero, d, 1.0)
        t_max = np.where(nonzero, (lower + (idx + (step > 0)) * cell - o) / safe, np.inf)
        t_delta = np.where(nonzero, cell / np.abs(safe), np.inf)
        while True:
            axis = int(np.argmin(t_max))
            t_next = min(float(t_max[axis]), t_exit)
            if t_next > t:
                cells.append(idx.copy())
                t0s.append(t)
                t1s.append(t_next)
            if t_next >= t_exit:
                break
            t = t_next
            idx[axis] += step[axis]
            t_max[axis] += t_delta[axis]
            if not 0 <= idx[axis] < dims[axis]:
                break
    # END SOLUTION
    return np.array(cells, dtype=np.int64).reshape(-1, 3), np.array(t0s, dtype=np.float64), np.array(t1s, dtype=np.float64)
