"""
Condition a synthesis on a start
================================

A synthesized movement is the mean of a Gaussian over the whole trajectory. Fixing some
coordinates of the first frame conditions that Gaussian exactly: the movement starts
where the robot's or the person's hand really is, and the rest of the arm follows the
correlations the model learned. Here only the fingertip's start is fixed, 4 cm to the
right, 3 cm nearer and 3 cm higher than the mean start.
"""

import matplotlib.pyplot as plt
import numpy as np

import parametric_hmm as ph

raster = ph.datasets.table_raster(3, 3)
train = ph.datasets.simulate_table_top("point", raster, repetitions=5, seed=0)
point = ph.ParametricHMM().fit(train)

setting = np.array([0.15, 0.25])
free = point.synthesize(setting)

# NaN marks a free coordinate: only the fingertip's x, y, z are fixed.
tip = train.point_columns("index_tip")
start = np.full(free.shape[1], np.nan)
start[tip] = free[0, tip] + [0.04, -0.03, 0.03]

conditioned, std = point.synthesize(setting, start=start, return_std=True)
print("fingertip start:", conditioned[0, tip], "(asked:", start[tip], ")")

fig = ph.plots.plot_trajectory_distribution(point, setting, start=start)
plt.show()
