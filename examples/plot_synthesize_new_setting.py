"""
Synthesize a movement at a new setting
======================================

Train a :class:`~parametric_hmm.ParametricHMM` on pointing movements recorded at the nine
targets of a 3x3 raster on a table, then synthesize the movement for a target between
them. The setting is the target's position on the table (depth, width, in metres).
"""

import matplotlib.pyplot as plt
import numpy as np

import parametric_hmm as ph

# Five simulated repetitions at each of the nine raster targets.
raster = ph.datasets.table_raster(3, 3)
train = ph.datasets.simulate_table_top("point", raster, repetitions=5, seed=0)
point = ph.ParametricHMM().fit(train)

# A target that was never demonstrated, between four exemplars.
setting = np.array([0.35, 0.18])
movement = point.synthesize(setting)
print(movement.shape, "frames x coordinates at", point.rate_, "Hz")

fig = ph.plots.plot_synthesis(point, setting, train)
fig.suptitle(f"Pointing synthesized at target {setting} m")
plt.show()
