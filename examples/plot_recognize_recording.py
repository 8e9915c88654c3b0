"""
Recognize a recording: its type and its setting
===============================================

Two models, pointing and grasping, each trained on a 3x3 raster of table targets. A
:class:`~parametric_hmm.MovementRecognizer` names the type of a new recording and
estimates where on the table it went, including targets between the exemplars. The
figure shows the log-likelihood of the recording over the setting plane with the
estimate and the truth.
"""

import matplotlib.pyplot as plt
import numpy as np

import parametric_hmm as ph

raster = ph.datasets.table_raster(3, 3)
models = {
    kind: ph.ParametricHMM().fit(
        ph.datasets.simulate_table_top(kind, raster, repetitions=5, seed=seed)
    )
    for seed, kind in enumerate(["point", "grasp"])
}
recognizer = ph.MovementRecognizer(models)

# A recording at a target that no training movement went to.
truth = np.array([0.33, 0.31])
test = ph.datasets.simulate_table_top("grasp", [truth], seed=7)
result = recognizer.recognize(test.sequences[0])
print(f"type {result.label}, setting {np.round(result.setting, 3)}, truth {truth}")
print("probabilities:", {k: round(float(v), 3) for k, v in result.probabilities.items()})

# The likelihood surface of the recognized type over the table.
model = models[result.label]
xs = np.linspace(-0.25, 0.55, 33)
ys = np.linspace(0.1, 0.4, 13)
grid = np.stack(np.meshgrid(xs, ys), axis=-1)  # (n_y, n_x, 2)
surface = model.loglik_surface(test.sequences[0], grid)
fig = ph.plots.plot_loglik_surface(
    xs, ys, surface, estimate=result.setting, truth=truth, title=f"log P(X | {result.label}, p)"
)
plt.show()
