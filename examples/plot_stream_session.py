"""
Stream a session: online recognition
====================================

A :class:`~parametric_hmm.StreamingRecognizer` takes a tracker's frames one at a time,
cuts the stream into movements at the rests between them and reports one
:class:`~parametric_hmm.Event` per movement, with its type and setting, shortly after it
ends. The session here is simulated: eight pointing and grasping movements with 3 cm
tracker noise and dropped frames (NaN rows).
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
session = ph.datasets.simulate_session(8, tracker_noise=0.03, seed=1)
online = ph.StreamingRecognizer(
    ph.MovementRecognizer(models, observation_noise=0.03), rate=session.rate
)

events = []
for frame in session.frames:
    events.extend(online.update(frame))

fig, ax = plt.subplots(figsize=(8, 2.8))
tip = session.frames[:, 4 * 3 + 1]  # the fingertip (fifth point), y coordinate
time = np.arange(len(tip)) / session.rate
ax.plot(time, tip, color="0.6", lw=0.8, label="fingertip y (tracker)")
for truth in session.movements:
    ax.axvspan(
        truth.start_frame / session.rate,
        truth.end_frame / session.rate,
        color="tab:blue" if truth.label == "point" else "tab:orange",
        alpha=0.15,
    )
for event in events:
    middle = 0.5 * (event.start_frame + event.end_frame) / session.rate
    ax.annotate(event.label, (middle, np.nanmax(tip)), ha="center", fontsize=8)
ax.set_xlabel("time (s)")
ax.set_ylabel("m")
ax.set_title(
    f"{len(events)} events for {len(session.movements)} movements "
    "(shaded: truth, blue point, orange grasp)"
)
fig.tight_layout()
for event, truth in zip(events, session.movements, strict=False):
    print(
        f"{event.label:6s} {np.round(event.setting, 2)}   truth {truth.label:6s} "
        f"{np.round(truth.setting, 2)}"
    )
plt.show()
