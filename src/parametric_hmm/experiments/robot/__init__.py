"""The robot demo: learned movements drive a simulated Franka Panda.

Two demonstrations from the paper's last section (docs/design.md §1.6), brought to
a physics simulator:

1. **Synthesis for a robot.** Reach-and-grasp and pointing movements are
   demonstrated to the robot at the 3×3 training raster of the table region
   as joint-angle trajectories (made by the simulator's inverse kinematics
   along a smooth, slightly curved minimum-jerk hand path, varied from
   repetition to repetition), a :class:`~parametric_hmm.ParametricHMM` is
   trained on them in joint space, and its synthesized movements are executed
   under position control at the 5×7 test raster. They are measured against
   two baselines in the same run: bilinear blending of the exemplars' mean
   joint trajectories, and direct inverse kinematics along straight segments
   (which knows the answer: the ceiling).
2. **Interaction.** A simulated person (the table-top simulator, with tracker
   noise) points at objects on the table; a streaming recognizer reports the
   movement type and the pointed-at position as each movement ends; the robot
   grasps the object nearest that position and puts it into a box.

Frames
------
The person's table frame is the one of :mod:`parametric_hmm.datasets`
(x to the person's right, y forward across the table, z up). The robot's frame
is described in :mod:`parametric_hmm.experiments.robot.world`. The person sits
across the table facing the robot; :class:`TableTransform` maps one frame into
the other, so the robot's rasters are the person's rasters, moved rigidly.

A trajectory here is an array of shape (n_frames, 8): the seven arm joint
angles (radians) and the commanded opening between the fingers (metres).

Modules
-------
``world`` the pybullet world (a Panda, a table, cubes, a box); ``camera``
its viewpoint and rendered image; ``frames`` the person's and the robot's
table frames; ``paths`` demonstration hand paths
and their inverse kinematics; ``demonstrations`` demonstrating at a raster,
and the exemplar-blending baseline; ``policies`` trajectories from learned
PHMMs; ``execution`` running trajectories and measuring them;
``interaction`` the pointing-and-picking loop; ``pictures`` camera frames
and plots; ``demo`` the whole run. Everything public is importable from
this package.
"""

from parametric_hmm.datasets.simulator.motion import minimum_jerk
from parametric_hmm.experiments.robot.demo import (
    METHODS,
    format_report,
    run_robot_demo,
    train_human_recognizer,
)
from parametric_hmm.experiments.robot.demonstrations import (
    Demonstrations,
    ExemplarBlend,
    record_demonstrations,
)
from parametric_hmm.experiments.robot.execution import (
    Execution,
    ReachTrial,
    evaluate_methods,
    execute,
    key_frame,
    limit_violation,
    peak_jerk,
    reach_error,
    summarize_trials,
)
from parametric_hmm.experiments.robot.frames import (
    GRASP_HEIGHT,
    KINDS,
    LIFT_HEIGHT,
    RATE,
    TableTransform,
)
from parametric_hmm.experiments.robot.interaction import (
    PickReport,
    SessionReport,
    place_objects,
    run_session,
)
from parametric_hmm.experiments.robot.paths import (
    DemonstrationVariability,
    ik_trajectory,
    pointing_pose,
)
from parametric_hmm.experiments.robot.pictures import (
    FrameRecorder,
    plot_joint_trajectories,
    save_gif,
    save_strip,
)
from parametric_hmm.experiments.robot.policies import PHMMPolicy, transport_trajectory

__all__ = [
    "GRASP_HEIGHT",
    "KINDS",
    "LIFT_HEIGHT",
    "METHODS",
    "RATE",
    "DemonstrationVariability",
    "Demonstrations",
    "Execution",
    "ExemplarBlend",
    "FrameRecorder",
    "PHMMPolicy",
    "PickReport",
    "ReachTrial",
    "SessionReport",
    "TableTransform",
    "evaluate_methods",
    "execute",
    "format_report",
    "ik_trajectory",
    "key_frame",
    "limit_violation",
    "minimum_jerk",
    "peak_jerk",
    "place_objects",
    "plot_joint_trajectories",
    "pointing_pose",
    "reach_error",
    "record_demonstrations",
    "run_robot_demo",
    "run_session",
    "save_gif",
    "save_strip",
    "summarize_trials",
    "train_human_recognizer",
    "transport_trajectory",
]
