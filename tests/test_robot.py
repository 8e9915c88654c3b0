"""Tests of the robot demo: the pybullet world, demonstrations, policies, the interaction loop."""

from __future__ import annotations

import sys

import numpy as np
import pytest

pytest.importorskip(
    "pybullet",
    reason='the robot demo needs the optional extra: pip install "parametric-hmm[robot]"',
)

from scipy.spatial.transform import Rotation

from parametric_hmm.datasets import resample
from parametric_hmm.experiments import robot as R
from parametric_hmm.experiments.robot.world import (
    ARM_JOINTS,
    FINGER_JOINTS,
    HOME_POSE,
    PandaWorld,
    require_pybullet,
)

# Demonstrations, physics and trained joint-space PHMMs: the whole module is slow.
pytestmark = pytest.mark.slow

TRAIN_RASTER = np.array([(x, y) for x in (0.35, 0.5, 0.65) for y in (-0.4, 0.0, 0.4)])


@pytest.fixture(scope="module")
def kinematics():
    with PandaWorld(box_position=None) as world:
        yield world


@pytest.fixture(scope="module")
def world():
    with PandaWorld() as world:
        yield world


@pytest.fixture(scope="module")
def grasp_demos(kinematics):
    return R.record_demonstrations(kinematics, "grasp", TRAIN_RASTER, repetitions=3, seed=0)


@pytest.fixture(scope="module")
def policies(kinematics, grasp_demos):
    return {
        "phmm": R.PHMMPolicy(kinematics, grasp_demos),
        "phmm_hand": R.PHMMPolicy(kinematics, grasp_demos, hand_space=True),
    }


# ------------------------------------------------------------------ the world


def _dh(a, d, alpha, theta):
    """Craig's modified Denavit-Hartenberg transform."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _panda_grasp_point(q):
    """Forward kinematics from Franka's published DH table, flange 0.107 m, fingers 0.105 m."""
    a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088]
    d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0]
    alpha = [0.0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2]
    T = np.eye(4)
    for row in zip(a, d, alpha, q, strict=True):
        T = T @ _dh(*row)
    return T @ _dh(0.0, 0.107, 0.0, -np.pi / 4) @ _dh(0.0, 0.105, 0.0, 0.0)


def test_loaded_panda_has_seven_revolute_arm_joints_and_two_prismatic_fingers(kinematics):
    client, robot = kinematics.client, kinematics.robot
    arm = [client.getJointInfo(robot, j) for j in ARM_JOINTS]
    fingers = [client.getJointInfo(robot, j) for j in FINGER_JOINTS]
    assert [i[1].decode() for i in arm] == [f"panda_joint{k}" for k in range(1, 8)]
    assert all(i[2] == client.JOINT_REVOLUTE for i in arm)
    assert [i[1].decode() for i in fingers] == ["panda_finger_joint1", "panda_finger_joint2"]
    assert all(i[2] == client.JOINT_PRISMATIC for i in fingers)
    np.testing.assert_allclose(kinematics.upper_limits[[3, 5]], [0.0, 3.8223])


def test_end_effector_pose_matches_franka_dh_kinematics(kinematics):
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = rng.uniform(kinematics.lower_limits, kinematics.upper_limits)
        kinematics.reset(q)
        position, quaternion = kinematics.end_effector_pose()
        T = _panda_grasp_point(q)
        np.testing.assert_allclose(position, T[:3, 3], atol=1e-6)
        np.testing.assert_allclose(Rotation.from_quat(quaternion).as_matrix(), T[:3, :3], atol=1e-6)


def test_solve_ik_along_a_path_reaches_top_down_poses(kinematics):
    q = HOME_POSE
    target = np.array([0.6, -0.3, 0.05])
    start = _panda_grasp_point(HOME_POSE)[:3, 3]
    for s in np.linspace(0.0, 1.0, 60):
        q = kinematics.solve_ik(start + s * (target - start), seed=q)
    T = _panda_grasp_point(q)
    np.testing.assert_allclose(T[:3, 3], target, atol=1e-4)
    np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, -1.0], atol=1e-3)  # fingers point down


def test_within_limits_and_limit_violation(kinematics):
    inside = HOME_POSE.copy()
    outside = HOME_POSE.copy()
    outside[3] = 0.05  # joint 4 may not exceed 0 rad
    assert kinematics.within_limits(np.stack([inside, outside])).tolist() == [True, False]
    trajectory = np.column_stack([np.stack([inside, outside]), [0.04, 0.04]])
    assert R.limit_violation(kinematics, trajectory) == pytest.approx(0.05)
    assert R.limit_violation(kinematics, trajectory[:1].repeat(2, axis=0)) == 0.0


def test_gripper_lifts_a_cube_it_closes_on(world, kinematics):
    trajectory = R.ik_trajectory(kinematics, "grasp", (0.5, 0.1))
    world.remove_objects()
    cube = world.add_cube((0.5, 0.1))
    assert not world.is_lifted(cube)
    execution = R.execute(world, trajectory, cube=cube)
    assert execution.lifted and world.is_lifted(cube)


def test_render_gives_an_rgb_image_with_content(world):
    image = world.render()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    assert image.std() > 10


def test_require_pybullet_names_the_extra_when_missing(monkeypatch):
    monkeypatch.setitem(sys.modules, "pybullet", None)
    with pytest.raises(ImportError, match=r'pip install "parametric-hmm\[robot\]"'):
        require_pybullet()


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda w: w.add_cube((0.5,)), "xy must be two finite numbers"),
        (lambda w: w.command(np.zeros(6), 0.0), "expected 7 finite arm joint angles"),
        (lambda w: w.within_limits(np.zeros(5)), r"shape \(\.\.\., 7\)"),
        (lambda w: w.show_points(np.zeros((3, 2))), r"points must have shape \(n, 3\)"),
    ],
)
def test_world_rejects_bad_input(kinematics, call, message):
    with pytest.raises(ValueError, match=message):
        call(kinematics)


def test_world_rejects_a_bad_time_step():
    with pytest.raises(ValueError, match="time_step must be a positive number"):
        PandaWorld(time_step=0.0)


# ---------------------------------------------------------- frames and paths


def test_table_transform_is_a_rigid_rotation_with_an_inverse():
    transform = R.TableTransform.from_raster([[-0.25, 0.1], [0.55, 0.4]])
    assert transform.human_centre == pytest.approx((0.15, 0.25))
    points = np.random.default_rng(2).uniform(-1, 1, size=(20, 2))
    moved = transform.to_robot(points)
    np.testing.assert_allclose(transform.to_human(moved), points, atol=1e-12)
    np.testing.assert_allclose(
        np.linalg.norm(moved[:, None] - moved[None], axis=-1),
        np.linalg.norm(points[:, None] - points[None], axis=-1),
        atol=1e-12,
    )
    # The person's forward (+y) points towards the robot (-x), their right (+x) to the robot's +y.
    np.testing.assert_allclose(
        transform.to_robot([0.15, 0.35]) - transform.robot_centre, [-0.1, 0.0], atol=1e-12
    )
    np.testing.assert_allclose(
        transform.to_robot([0.25, 0.25]) - transform.robot_centre, [0.0, 0.1], atol=1e-12
    )


def test_table_transform_rejects_a_malformed_raster():
    with pytest.raises(ValueError, match=r"human_positions must have shape \(n, 2\)"):
        R.TableTransform.from_raster([0.1, 0.2, 0.3])


def test_minimum_jerk_profile_has_its_closed_form_boundary_conditions():
    tau = np.linspace(0.0, 1.0, 2001)
    s = R.minimum_jerk(tau)
    assert s[0] == 0.0 and s[-1] == 1.0 and R.minimum_jerk(0.5) == pytest.approx(0.5)
    velocity = np.gradient(s, tau)
    np.testing.assert_allclose(velocity, 30 * tau**2 * (1 - tau) ** 2, atol=1e-5)
    assert np.all(np.diff(s) >= 0)


def test_peak_jerk_of_a_cubic_is_six_times_its_leading_coefficient():
    t = np.arange(50) / R.RATE
    trajectory = np.zeros((50, 8))
    trajectory[:, 2] = 0.7 * t**3
    trajectory[:, 5] = -2.0 * t**3
    assert R.peak_jerk(trajectory) == pytest.approx(12.0, rel=1e-6)


def test_reach_error_for_pointing_is_the_distance_from_the_pointing_ray():
    positions = np.array([[0.4, 0.0, 0.3], [0.5, 0.0, 0.3], [0.45, 0.0, 0.3]])
    axes = np.array([[0.0, 0.0, -1.0]] * 3)
    execution = R.Execution(positions, axes, lifted=False)
    trajectory = np.zeros((3, 8))
    # The key frame is the one farthest from the start; its ray hits (0.5, 0, 0.02).
    assert R.key_frame("point", trajectory, execution) == 1
    assert R.reach_error("point", trajectory, execution, (0.5, 0.03)) == pytest.approx(0.03)
    assert R.reach_error("point", trajectory, execution, (0.5, 0.0)) == pytest.approx(0.0)


def test_reach_error_for_grasping_is_measured_when_the_fingers_start_to_close():
    trajectory = np.zeros((5, 8))
    trajectory[:, 7] = [0.04, 0.08, 0.06, 0.03, 0.0]
    positions = np.array(
        [[0.0, 0.0, 0.3], [0.1, 0.0, 0.2], [0.5, 0.0, 0.02], [0.5, 0.01, 0.02], [0.5, 0.0, 0.1]]
    )
    execution = R.Execution(positions, np.tile([0.0, 0.0, -1.0], (5, 1)), lifted=False)
    assert R.key_frame("grasp", trajectory, execution) == 3
    assert R.reach_error("grasp", trajectory, execution, (0.5, 0.0)) == pytest.approx(0.01)


@pytest.mark.parametrize("kind", R.KINDS)
def test_ik_trajectory_starts_at_home_and_reaches_its_target(kinematics, kind):
    target = (0.55, 0.25)
    trajectory = R.ik_trajectory(kinematics, kind, target)
    assert trajectory.shape[1] == 8
    np.testing.assert_allclose(trajectory[0, :7], HOME_POSE, atol=1e-3)
    positions, axes = kinematics.forward_kinematics(trajectory[:, :7])
    execution = R.Execution(positions, axes, lifted=False)
    assert R.reach_error(kind, trajectory, execution, target) < 1e-3
    assert kinematics.within_limits(trajectory[:, :7]).all()


def test_record_demonstrations_varies_between_repetitions(grasp_demos, kinematics):
    assert len(grasp_demos.sequences) == 27
    assert grasp_demos.exemplar.tolist() == [e for e in range(9) for _ in range(3)]
    first, second = grasp_demos.sequences[:2]
    assert len(first) != len(second) or not np.allclose(first, second)
    scatter = np.linalg.norm(grasp_demos.settings - TRAIN_RASTER[grasp_demos.exemplar], axis=1)
    assert 0 < scatter.max() < 0.01
    for sequence, target in zip(grasp_demos.sequences[:3], grasp_demos.settings[:3], strict=True):
        positions, axes = kinematics.forward_kinematics(sequence[:, :7])
        execution = R.Execution(positions, axes, lifted=False)
        assert R.reach_error("grasp", sequence, execution, target) < 1e-3


def test_record_demonstrations_rejects_bad_input(kinematics):
    with pytest.raises(ValueError, match="kind must be one of"):
        R.record_demonstrations(kinematics, "wave", TRAIN_RASTER)
    with pytest.raises(ValueError, match="repetitions must be a positive integer"):
        R.record_demonstrations(kinematics, "grasp", TRAIN_RASTER, repetitions=0)
    with pytest.raises(ValueError, match=r"raster must have shape \(n, 2\)"):
        R.record_demonstrations(kinematics, "grasp", TRAIN_RASTER[:, :1])


# ----------------------------------------------------------------- policies


def test_blend_at_an_exemplar_is_the_mean_of_its_repetitions(grasp_demos):
    blend = R.ExemplarBlend(grasp_demos, n_samples=50)
    members = [
        s for s, e in zip(grasp_demos.sequences, grasp_demos.exemplar, strict=True) if e == 4
    ]
    expected = np.mean([resample(s, 50) for s in members], axis=0)
    duration = np.mean([len(s) - 1 for s in members])
    result = blend.synthesize(TRAIN_RASTER[4])
    np.testing.assert_allclose(result, resample(expected, round(duration) + 1), atol=1e-12)


def test_blend_needs_a_full_raster(grasp_demos):
    partial = R.Demonstrations(
        "grasp",
        grasp_demos.sequences[:6],
        grasp_demos.settings[:6],
        np.array([0, 0, 0, 1, 1, 1]),
        TRAIN_RASTER[:2],
        grasp_demos.rate,
    )
    with pytest.raises(ValueError, match="full rectilinear raster of at least 2x2"):
        R.ExemplarBlend(partial)


@pytest.mark.parametrize("name", ["phmm", "phmm_hand"])
def test_synthesized_trajectories_stay_within_joint_limits(policies, kinematics, name):
    test_raster = np.array(
        [(x, y) for x in np.linspace(0.35, 0.65, 5) for y in np.linspace(-0.4, 0.4, 7)]
    )
    # Every position for the joint-space model; the slower hand projection on every fourth.
    for p in test_raster if name == "phmm" else test_raster[::4]:
        trajectory = policies[name].trajectory(p)
        assert trajectory.shape[1] == 8
        assert R.limit_violation(kinematics, trajectory) == 0.0


def test_synthesis_at_an_exemplar_reaches_within_2_cm_and_lifts_the_cube(
    policies, world, grasp_demos
):
    target = grasp_demos.settings[grasp_demos.exemplar == 1].mean(axis=0)
    trajectory = policies["phmm"].trajectory(target)
    world.remove_objects()
    cube = world.add_cube(target)
    execution = R.execute(world, trajectory, cube=cube)
    assert R.reach_error("grasp", trajectory, execution, target) < 0.02
    assert execution.lifted


def test_hand_space_projection_fixes_the_joint_space_miss_between_exemplars(policies, kinematics):
    target = np.array([0.425, 0.2])  # the middle of a raster cell
    errors = {}
    for name, policy in policies.items():
        trajectory = policy.trajectory(target)
        positions, axes = kinematics.forward_kinematics(trajectory[:, :7])
        errors[name] = R.reach_error(
            "grasp", trajectory, R.Execution(positions, axes, False), target
        )
    assert errors["phmm"] > 0.02  # joint angles are not linear in the table position
    assert errors["phmm_hand"] < 0.002


def test_execute_rejects_a_malformed_trajectory(world):
    with pytest.raises(ValueError, match=r"shape \(n_frames >= 2, 8\)"):
        R.execute(world, np.zeros((10, 7)))
    with pytest.raises(ValueError, match="must be finite"):
        R.execute(world, np.full((10, 8), np.nan))


# --------------------------------------------------------------- interaction


def test_place_objects_keeps_them_apart_inside_the_region():
    region = (-0.25, 0.55, 0.10, 0.40)
    objects = R.place_objects(5, region, seed=3, separation=0.18)
    distances = np.linalg.norm(objects[:, None] - objects[None], axis=-1)
    assert distances[np.triu_indices(5, 1)].min() >= 0.18
    assert np.all(objects >= [-0.22, 0.13]) and np.all(objects <= [0.52, 0.37])
    with pytest.raises(ValueError, match="do not fit into the region"):
        R.place_objects(40, region, separation=0.12)


def test_run_session_needs_a_box(kinematics):
    with pytest.raises(ValueError, match="needs a world with a box"):
        R.run_session(
            kinematics, kinematics, None, None, R.TableTransform((0.0, 0.0)), [[0.0, 0.2]]
        )


@pytest.fixture(scope="module")
def streaming(paper_models):
    import parametric_hmm as ph

    # The paper's training design (3x3 raster, 10 repetitions), as in the demo
    # (train_human_recognizer fits the same models: fit_per_type with the defaults).
    recognizer = ph.MovementRecognizer(paper_models, observation_noise=0.02)
    return ph.StreamingRecognizer(recognizer, R.RATE)


def test_interaction_loop_picks_the_right_objects_with_2_cm_tracker_noise(
    world, kinematics, policies, streaming
):
    from parametric_hmm.datasets import table_raster

    transform = R.TableTransform.from_raster(table_raster(3, 3))
    # An equilateral triangle of side 18 cm (the demo's spacing), one corner in the far row.
    objects = np.array([[0.0, 0.2], [0.18, 0.2], [0.09, 0.2 + 0.09 * np.sqrt(3)]])
    session = R.run_session(
        world,
        kinematics,
        streaming,
        policies["phmm_hand"].trajectory,
        transform,
        objects,
        noise=0.02,
        seed=1,
    )
    assert sorted(p.target for p in session.picks) == [0, 1, 2]
    assert all(p.label == "point" for p in session.picks)
    assert all(p.correct for p in session.picks)
    assert all(p.position_error < 0.09 for p in session.picks)  # half the spacing
    assert session.success_rate == pytest.approx(np.mean([p.in_box for p in session.picks]))
    assert session.success_rate == 1.0


# ------------------------------------------------------------------ pictures


def test_pictures_are_written(tmp_path, world):
    frame = world.render()
    R.save_strip([("a", frame), ("b", frame)], tmp_path / "strip.png")
    R.save_gif([frame, frame[::-1].copy()], tmp_path / "anim.gif")
    figure = R.plot_joint_trajectories({"x": np.zeros((10, 8))}, title="joints")
    assert len(figure.axes) == 8 and len(figure.axes[0].lines) == 1
    figure.savefig(tmp_path / "joints.png")
    from PIL import Image

    with Image.open(tmp_path / "strip.png") as strip:
        assert strip.size == (2 * 320, 240 + 22)
    with Image.open(tmp_path / "anim.gif") as gif:
        assert gif.n_frames == 2
    assert (tmp_path / "joints.png").stat().st_size > 0
    with pytest.raises(ValueError, match="at least one frame"):
        R.save_gif([], tmp_path / "empty.gif")


def test_robot_demo_command_without_pybullet_names_the_extra_and_exits_2(
    monkeypatch, tmp_path, capsys
):
    from parametric_hmm.cli import main

    monkeypatch.setitem(sys.modules, "pybullet", None)
    assert main(["robot-demo", "--out", str(tmp_path / "robot")]) == 2
    error = capsys.readouterr().err
    assert error.startswith("phmm: error: the robot demo needs pybullet")
    assert 'pip install "parametric-hmm[robot]"' in error
    assert "Traceback" not in error


def test_robot_demo_command_parses_its_options():
    from parametric_hmm.cli import build_parser

    args = build_parser().parse_args(
        ["robot-demo", "--out", "x", "--objects", "3", "--noise", "0.02", "--seed", "4"]
    )
    assert (args.out, args.objects, args.noise, args.seed) == ("x", 3, 0.02, 4)
    defaults = build_parser().parse_args(["robot-demo"])
    assert (defaults.objects, defaults.noise, defaults.seed) == (5, 0.03, 0)
