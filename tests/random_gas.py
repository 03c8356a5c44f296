"""Random particle sets for the engine tests."""
import numpy as np


def uniform_positions(rng, dim, n, box):
    """n points uniform in the periodic box centred on 0, as (n, 3) with the unused axes 0."""
    pos = np.zeros((n, 3))
    for k in range(dim):
        pos[:, k] = (rng.random(n) - 0.5) * box[k]
    return pos
