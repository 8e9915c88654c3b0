"""BVH: parsing, forward kinematics (hand-computed cases, scipy rotations, pybvh) and errors."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from _formats import ARM_BVH, write_arm_bvh
from parametric_hmm.datasets import FormatError, detect_format, load_bvh, load_movements
from parametric_hmm.datasets.formats.bvh import parse_bvh

CHAIN = """\
HIERARCHY
ROOT A
{{
  OFFSET 7 7 7
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT B
  {{
    OFFSET 10 0 0
    CHANNELS 3 {order}
    End Site
    {{
      OFFSET 0 5 0
    }}
  }}
}}
MOTION
Frames: {n}
Frame Time: 0.01
{rows}
"""


def chain(tmp_path, order, rows):
    path = tmp_path / "chain.bvh"
    text = "\n".join(" ".join(str(v) for v in row) for row in rows)
    path.write_text(CHAIN.format(order=order, n=len(rows), rows=text))
    return path


def test_forward_kinematics_matches_a_hand_computed_chain(tmp_path):
    # Root moved to (1, 2, 3) (position channels replace its offset) and turned 90 degrees
    # about z: Rz(90) (x, y, z) = (-y, x, z), so B = (1, 2, 3) + Rz (10, 0, 0) = (1, 12, 3).
    # B turned 90 degrees about x: Rx(90) (x, y, z) = (x, -z, y), so its end site is
    # B + Rz Rx (0, 5, 0) = B + Rz (0, 0, 5) = (1, 12, 8).
    path = chain(tmp_path, "Zrotation Xrotation Yrotation", [[1, 2, 3, 90, 0, 0, 0, 90, 0]] * 2)
    loaded = load_bvh(path, units="m")
    assert loaded.point_names == ["A", "B", "B_end"] and loaded.rate == 100.0
    np.testing.assert_allclose(loaded[0][0], [1, 2, 3, 1, 12, 3, 1, 12, 8], atol=1e-12)
    in_cm = load_bvh(path)  # the default: centimetres
    np.testing.assert_allclose(in_cm[0], loaded[0] / 100, atol=1e-14)


def test_rotation_channels_apply_in_the_order_listed(tmp_path):
    # Same angles (x = 90, z = 90), two orders. Z X Y: Rz Rx (0, 5, 0) = Rz (0, 0, 5) = (0, 0, 5).
    # X Y Z: Rx Rz (0, 5, 0) = Rx (-5, 0, 0) = (-5, 0, 0). B sits at the root's offset-free
    # position (0, 0, 0) + (10, 0, 0).
    zxy = chain(tmp_path, "Zrotation Xrotation Yrotation", [[0, 0, 0, 0, 0, 0, 90, 90, 0]])
    np.testing.assert_allclose(load_bvh(zxy, units="m")[0][0, 6:], [10, 0, 5], atol=1e-12)
    xyz = chain(tmp_path, "Xrotation Yrotation Zrotation", [[0, 0, 0, 0, 0, 0, 90, 0, 90]])
    np.testing.assert_allclose(load_bvh(xyz, units="m")[0][0, 6:], [5, 0, 0], atol=1e-12)


def reference_positions(path):
    """World positions by scipy's intrinsic Euler rotations, joint by joint from the root."""
    joints, frames, _ = parse_bvh(path)
    positions = np.zeros((len(frames), len(joints), 3))
    for t, values in enumerate(frames):
        world = []
        for k, joint in enumerate(joints):
            rotations = [c for c in joint.channels if c.endswith("rotation")]
            angles = [values[joint.first_channel + joint.channels.index(c)] for c in rotations]
            local = (
                Rotation.from_euler("".join(c[0] for c in rotations), angles, degrees=True)
                if rotations
                else Rotation.identity()
            )
            offset = joint.offset.copy()
            for c, channel in enumerate(joint.channels):
                if channel.endswith("position"):
                    offset["XYZ".index(channel[0])] = values[joint.first_channel + c]
            if joint.parent < 0:
                world.append(local)
                positions[t, k] = offset
            else:
                parent = world[joint.parent]
                world.append(parent * local)
                positions[t, k] = parent.apply(offset) + positions[t, joint.parent]
    return positions


def test_forward_kinematics_agrees_with_scipy_rotations_on_a_moving_arm(tmp_path):
    frames = write_arm_bvh(tmp_path / "arm.bvh", n_frames=30, seed=3)
    loaded = load_bvh(tmp_path / "arm.bvh")  # centimetres
    expected = reference_positions(tmp_path / "arm.bvh") / 100
    np.testing.assert_allclose(loaded[0].reshape(len(frames), -1, 3), expected, atol=1e-12)
    assert loaded.rate == pytest.approx(120.0, rel=1e-4)


def test_forward_kinematics_agrees_with_pybvh(tmp_path):
    pybvh = pytest.importorskip("pybvh")
    write_arm_bvh(tmp_path / "arm.bvh", n_frames=25, seed=5)
    ours = load_bvh(tmp_path / "arm.bvh", units="cm", end_sites=False)
    theirs = pybvh.read_bvh_file(tmp_path / "arm.bvh")
    names = [node.name for node in theirs.nodes]
    joints = [names.index(name) for name in ours.point_names]
    peer = theirs.node_positions()[:, joints] / 100
    np.testing.assert_allclose(ours[0].reshape(peer.shape), peer, atol=1e-12)


def test_joint_angles_are_the_rotation_channels_in_radians_unwrapped(tmp_path):
    rows = [[0, 0, 0, 0, 0, 0, z, 10, -20] for z in (170, 179, -175, -160)]
    path = chain(tmp_path, "Zrotation Xrotation Yrotation", rows)
    angles = load_bvh(path, angles=True)
    assert angles.point_names == ["A", "B"] and angles.units == "rad"
    assert angles.metadata["angle_order"] == {"A": "ZXY", "B": "ZXY"}
    np.testing.assert_allclose(np.degrees(angles[0][:, 3]), [170, 179, 185, 200], atol=1e-9)
    np.testing.assert_allclose(np.degrees(angles[0][:, 4:]), [[10, -20]] * 4, atol=1e-9)
    picked = load_bvh(path, angles=True, point_names={"B": "elbow"})
    assert picked.point_names == ["elbow"]


def test_end_sites_are_optional_and_joints_can_be_chosen_and_renamed(tmp_path):
    write_arm_bvh(tmp_path / "arm.bvh")
    every = load_bvh(tmp_path / "arm.bvh")
    assert every.point_names[-1] == "Head_end" and "RightWrist_end" in every.point_names
    joints = load_bvh(tmp_path / "arm.bvh", end_sites=False)
    assert len(joints.point_names) == len(every.point_names) - 2
    hand = load_bvh(tmp_path / "arm.bvh", point_names={"RightWrist": "wrist", "Hips": "hips"})
    assert hand.point_names == ["wrist", "hips"]
    np.testing.assert_array_equal(hand[0][:, :3], every[0][:, every.point_columns("RightWrist")])
    assert detect_format(tmp_path / "arm.bvh") == "bvh"
    assert load_movements(tmp_path / "arm.bvh", label="wave").labels == ["wave"]


def bvh_cases():
    motion = "MOTION\nFrames: 1\nFrame Time: 0.01\n" + " ".join(["0"] * 21) + "\n"
    good = ARM_BVH + motion[len("MOTION\n") :]
    return [
        (good.replace("HIERARCHY", "HIERARCHIE"), r"line 1, column 1: expected 'HIERARCHY'"),
        (
            good.replace("OFFSET 0.00 20.00", "OFFSET 0.00 2O.00"),
            r"line 8, column 15: the offset '2O.00' is not a number",
        ),
        (
            good.replace("Xrotation Yrotation Zrotation", "Xrotation Yrotation Wrotation"),
            r"line 21, column 37: unknown channel 'Wrotation'",
        ),
        (
            good.replace(
                "CHANNELS 3 Zrotation Xrotation Yrotation\n\t\tJOINT R",
                "CHANNELS x Zrotation Xrotation Yrotation\n\t\tJOINT R",
            ),
            r"line 9, column 12: channel count 'x'",
        ),
        (
            good.replace("\t\t\t\t\t}\n\t\t\t\t}", "\t\t\t\t\t}\n\t\t\t\t", 1),
            r"line 39: the hierarchy ends where '}' was expected",
        ),
        (good.replace("JOINT Head", "JIONT Head"), r"line 29, column 3: expected JOINT, End Site"),
        (good.replace("JOINT Head", "JOINT Chest"), r"line 29, column 9: joint 'Chest' is defined"),
        (good.replace("MOTION\n", ""), r"no MOTION line"),
        (good.replace("Frames: 1", "Frames: 2"), r"line 43: 1 frame rows but 'Frames:' says 2"),
        (good.replace("Frames: 1", "Frames: one"), r"line 41: expected 'Frames: <count>'"),
        (good.replace("Frame Time: 0.01", "Frame Time: 0"), r"line 42: expected 'Frame Time: "),
        (good.replace(" 0\n", "\n"), r"line 43: 20 values where the hierarchy has 21 channels"),
        (good.replace("0 0 0 0\n", "0 0 0 x\n"), r"line 43, column 21: 'x' is not a finite number"),
        (good.replace("0 0 0 0\n", "0 0 0 nan\n"), r"line 43, column 21: 'nan' is not a finite"),
    ]


@pytest.mark.parametrize(("text", "message"), bvh_cases())
def test_malformed_bvh_names_file_line_and_column(tmp_path, text, message):
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(FormatError, match=r"bad\.bvh(, |: )" + message):
        load_bvh(path)


def test_bvh_angles_need_three_rotation_channels_per_joint(tmp_path):
    path = chain(tmp_path, "Zrotation Xrotation Yrotation", [[0] * 9])
    path.write_text(
        path.read_text()
        .replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 1 Zrotation")
        .replace("0 0 0 0 0 0 0 0 0", "0 0 0 0 0 0 0")
    )
    with pytest.raises(
        ValueError, match=r"joint 'B' has 1 rotation channels; angles=True needs three"
    ):
        load_bvh(path, angles=True)
    assert load_bvh(path, units="m").n_dims == 9
