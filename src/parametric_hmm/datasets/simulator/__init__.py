"""Table-top capture simulator: pointing and grasping by a seated person.

The built-in data set of the library, standing in for the paper's Vicon
sessions (docs/design.md §1.6): the seven tracked points of a person who sits at
a table and, starting and ending with the right arm hanging down, either
points at a position on the table top or grasps a small object there.

Frame (metres)
--------------
x to the person's right, y forward across the table, z up. The origin is on
the table top (z = 0) at its near edge (y = 0), straight ahead of the
person's midline (x = 0). The person (H = 1.75 m) sits with the hip joints
34 cm behind the edge (scaled with H), the sternum 24 cm from it, the right
shoulder 31 cm above the table top. The paper's table region, 80 cm wide and
30 cm deep, lies roughly in front of the right shoulder: ``TABLE_REGION`` =
x in [-0.25, 0.55], y in [0.10, 0.40]. Its far row needs the arm stretched
and the trunk leant forward, where the paper saw its errors grow. A
sequence's ``parameter`` is its target's table-top (x, y).

Kinematic model
---------------
* **Trunk**: a rigid body (sternum, right shoulder joint, right eye) that
  leans toward the target and turns about a pivot at the hips. Geometry from
  Winter's segment fractions of body height H (Winter, *Biomechanics and
  Motor Control of Human Movement*, 4th ed., 2009, fig. 4.1): shoulder
  0.288 H above the hip joint (0.818 H - 0.530 H), chest 0.190 H
  (0.720 H - 0.530 H), eye 0.406 H (0.936 H - 0.530 H), shoulder joint
  0.10 H right of the midline (inside half the shoulder width 0.259 H). The
  seat is 0.28 m below the table top (a 0.45 m chair at a 0.73 m table).
* **Arm**: upper arm 0.186 H and forearm 0.146 H (Winter), rigid. The elbow
  is placed by analytic two-link inverse kinematics from the shoulder and
  the wrist at a *swivel angle* on the circle of possible elbows; at the
  target the swivel is the one of least discomfort (small wrist bend, elbow
  held low, below the shoulder, not across the chest, not under the table).
  The elbow stays within its range of motion (at most 145° of flexion).
* **Hand**: a rigid frame at the wrist (axes distal, palmar, radial) of
  length 0.108 H (Winter). The index knuckle marker is rigid in it; the
  index finger is a planar three-phalanx chain (45 : 26 : 20 mm at
  H = 1.75 m) whose joint angles change, and the thumb tip moves between key
  positions in the hand frame (the thumb has three or more degrees of
  freedom). The rigid segments, constant to numerical precision in every
  frame, are sternum-shoulder, shoulder-elbow, elbow-wrist and
  wrist-knuckle; knuckle-fingertip and wrist-thumb vary with the grip.

Movement
--------
rest (arm hanging, hand relaxed, palm to the thigh) -> reach -> hold ->
return -> rest. The wrist follows a smooth curve (a quadratic Bezier) from
the rest pose through a *via point* to the target pose with minimum-jerk
timing (Flash & Hogan 1985): at mid-reach the upper arm is swung back 35°
and the elbow flexed 120°, so the hand rises beside the body above the table
top before it goes forward over the table edge, and in the last part it
comes down onto the target from 5 cm above. The trunk lean and turn, the
elbow swivel, the wrist joint (the hand relative to the forearm, so the hand
follows the arm in between) and the fingers move with their own
minimum-jerk phases. The return is the time-reversed reach from a freshly
drawn rest posture. Reach and return times follow Fitts' law in the length
of the way from the resting wrist through the via point to the target
(0.25 s + 0.11 s per bit, target width 3 cm), the same for both types, so
point and grasp share their speed profiles. A movement lasts about 1.8 to
2.8 s (2.3 s on average).

* **point**: the index finger extends (it leads) and the thumb tucks in; the
  fingertip stops on the line from the eye to the target, at least 10 cm
  and on average 15 cm short of it; the finger aims at the target; the palm
  faces down and inward (thumb up-left).
* **grasp**: the thumb-index aperture opens to its maximum (about 10 cm) at
  65 % of the reach and closes (to about 3.8 cm) on a small object
  (``OBJECT_HEIGHT``) whose centre is the midpoint of the two fingertips;
  the hand is pitched 40° down toward the object, palm down. On the way
  back the hand opens again (release) and relaxes.

The trunk leans toward the target as far as needed to keep the elbow
slightly bent (arm at most 98.5 % of full extension), plus a little more for
far targets; more than 45° of lean means the target is out of reach
(``ValueError``). Subjects from about 1.55 m (``height``) reach the whole
``TABLE_REGION``.

Modules
-------
``body`` the constants, the subject's geometry and :class:`HumanVariability`;
``kinematics`` the trunk, the arm (two-link inverse kinematics with a swivel
angle) and the hand; ``poses`` the key poses (rest, via point, the pose at
the target); ``motion`` minimum-jerk timing and one whole movement;
``recording`` the public functions that make :class:`MovementSet` s. Names
with a leading underscore are private to this package.
"""

from .body import KINDS, OBJECT_HEIGHT, POINT_NAMES, TABLE_REGION, HumanVariability
from .motion import minimum_jerk
from .recording import paper_protocol, rest_pose, simulate_table_top, table_raster

__all__ = [
    "KINDS",
    "OBJECT_HEIGHT",
    "POINT_NAMES",
    "TABLE_REGION",
    "HumanVariability",
    "minimum_jerk",
    "paper_protocol",
    "rest_pose",
    "simulate_table_top",
    "table_raster",
]
