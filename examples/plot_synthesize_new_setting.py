"""
Synthesize a movement at a new setting
======================================

Train a :class:`~parametric_hmm.ParametricHMM` on pointing movements recorded at the nine
targets of a 3x3 raster on a table, then synthesize the movement for a target between
them. The setting is the target's position on the table (x, y, in metres); the figure
compares the synthesis with recordings at that target, which the model never saw.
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

# For comparison, five new simulated recordings at that target (never trained on).
recorded = ph.datasets.simulate_table_top("point", [setting], repetitions=5, seed=1)
fig = ph.plots.plot_synthesis(point, setting, recorded)
fig.suptitle(f"Pointing synthesized at target {setting} m, against five recordings there")
plt.show()
