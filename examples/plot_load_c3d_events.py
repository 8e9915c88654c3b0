"""
Load a C3D session cut by its events
====================================

Motion capture systems write a whole session into one C3D file and mark each trial with
events. Here a small session is written first with
:func:`~parametric_hmm.datasets.save_c3d` (three simulated pointing movements, a
``Start`` and an ``End`` event around each), then read back with
:func:`~parametric_hmm.datasets.load_c3d`, which cuts it into one trial per event pair
and gives each its label and setting. Needs the ``c3d`` extra (ezc3d).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import parametric_hmm as ph
from parametric_hmm.datasets import load_c3d, save_c3d

targets = np.array([[-0.15, 0.15], [0.15, 0.25], [0.45, 0.35]])
trials = ph.datasets.simulate_table_top("point", targets, seed=3)
rate = trials.rate

# One continuous recording: the trials back to back, events around each.
frames = np.concatenate(trials.sequences)
events, offset = [], 0
for sequence in trials.sequences:
    events.append(("General", "Start", offset / rate))
    events.append(("General", "End", (offset + len(sequence) - 1) / rate))
    offset += len(sequence)

folder = Path(tempfile.mkdtemp())
path = save_c3d(folder / "session.c3d", frames, trials.point_names, rate, events=events)

session = load_c3d(path, events=("Start", "End"), label="point", setting=targets)
print(session)

fig, ax = plt.subplots(figsize=(5, 4))
tip = session.point_columns("index_tip")
for sequence, setting in zip(session.sequences, session.settings, strict=True):
    xyz = sequence[:, tip]
    ax.plot(xyz[:, 0], xyz[:, 1], label=f"target {setting}")
ax.set_xlabel("fingertip x (m)")
ax.set_ylabel("fingertip y (m)")
ax.set_title(f"{len(session)} trials cut from {path.name} by its events")
ax.legend(fontsize=8)
ax.set_aspect("equal")
fig.tight_layout()
plt.show()
