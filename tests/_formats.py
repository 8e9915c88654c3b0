"""Writers of small fixture files in the real layouts of the capture systems' exports.

Each writes what the system writes (multi-row headers, tabs or commas,
empty cells or zeros for lost markers), from points in metres, so a loader
test reads a file it did not write itself.
"""

import numpy as np

from parametric_hmm.datasets import POINT_NAMES, simulate_table_top

LABELS = ["STRN", "RSHO", "RELB", "RWRA", "RFIN", "RKNU", "RTHU"]
MAPPING = dict(zip(LABELS, POINT_NAMES, strict=True))


def movement(seed=2):
    """One simulated grasp, metres, with 1 mm marker noise: a writable (n_frames, 21) array."""
    return np.array(simulate_table_top("grasp", [[0.15, 0.3]], seed=seed)[0])


def _mm(value):
    return "" if np.isnan(value) else f"{1000.0 * value:.6f}"


def write_vicon_csv(path, X, labels, *, rate=100, subject="Anna", devices=True, velocities=False):
    """A Nexus CSV export: an optional Devices section, then Trajectories (mm, empty = lost)."""
    lines = []
    if devices:  # a force plate at 10x the camera rate, as Nexus puts it first
        lines += [
            "Devices",
            str(10 * rate),
            ",,Force Plate 1 - Force,,",
            "Frame,Sub Frame,Fx,Fy,Fz",
        ]
        lines += [",,N,N,N"] + [f"1,{k},0.5,0.25,-700.1" for k in range(3)] + [""]
    per_marker = 6 if velocities else 3
    prefix = f"{subject}:" if subject else ""  # unlabelled markers have no subject
    names = "".join(f"{prefix}{name}" + "," * per_marker for name in labels)
    parts = ("X,Y,Z,X',Y',Z'," if velocities else "X,Y,Z,") * len(labels)
    units = ("mm,mm,mm,mm/s,mm/s,mm/s," if velocities else "mm,mm,mm,") * len(labels)
    lines += ["Trajectories", str(rate), ",," + names, "Frame,Sub Frame," + parts, ",," + units]
    for frame, row in enumerate(np.asarray(X), start=1):
        cells = []
        for k in range(len(labels)):
            xyz = [_mm(v) for v in row[3 * k : 3 * k + 3]]
            cells += xyz + (["1.0", "2.0", "3.0"] if velocities else [])
        lines.append(f"{frame},0," + ",".join(cells) + ",")
    path.write_text("\r\n".join(lines) + "\r\n", encoding="utf-8")
    return path


def write_qualisys_tsv(path, X, labels, *, rate=100, events=(), column_row=True, lost="0.000"):
    """A QTM 3D TSV export: header keys, optional events, the column row, frames (mm)."""
    X = np.asarray(X)
    header = [
        ("NO_OF_FRAMES", str(len(X))),
        ("NO_OF_CAMERAS", "8"),
        ("NO_OF_MARKERS", str(len(labels))),
        ("FREQUENCY", str(rate)),
        ("NO_OF_ANALOG", "0"),
        ("ANALOG_FREQUENCY", "0"),
        ("DESCRIPTION", "--"),
        ("TIME_STAMP", "2024-03-01, 10:12:31.517\t78.52367620"),
        ("DATA_INCLUDED", "3D"),
    ]
    lines = [f"{key}\t{value}" for key, value in header]
    lines += [f"EVENT\t{name}\t{frame}\t{frame / rate - 1 / rate:.3f}" for name, frame in events]
    lines.append("MARKER_NAMES\t" + "\t".join(labels))
    lines.append("TRAJECTORY_TYPES\t" + "\t".join(["Measured"] * len(labels)))
    if column_row:
        lines.append("Frame\tTime\t" + "\t".join(f"{n} {a}" for n in labels for a in "XYZ") + "\t")
    for frame, row in enumerate(X, start=1):
        cells = [lost if np.isnan(v) else f"{1000.0 * v:.3f}" for v in row]
        lead = [str(frame), f"{(frame - 1) / rate:.5f}"] if column_row else []
        lines.append("\t".join(lead + cells) + "\t")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def write_motion_analysis_trc(path, X, labels, *, rate=60.0):
    """A TRC as Motion Analysis Cortex writes it: trailing tabs, no blank line, empty = lost."""
    X = np.asarray(X)
    lines = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame"
        "\tOrigNumFrames",
        f"{rate:.2f}\t{rate:.2f}\t{len(X)}\t{len(labels)}\tmm\t{rate:.2f}\t1\t{len(X)}",
        "Frame#\tTime\t" + "\t\t\t".join(labels) + "\t\t\t",
        "\t\t" + "\t".join(f"{a}{k + 1}" for k in range(len(labels)) for a in "XYZ") + "\t",
    ]
    for frame, row in enumerate(X, start=1):
        lines.append(f"{frame}\t{(frame - 1) / rate:.5f}\t" + "\t".join(_mm(v) for v in row) + "\t")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


ARM_BVH = """\
HIERARCHY
ROOT Hips
{
\tOFFSET 0.00 0.00 0.00
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Chest
\t{
\t\tOFFSET 0.00 20.00 0.00
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tJOINT RightShoulder
\t\t{
\t\t\tOFFSET -15.00 25.00 0.00
\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\t\tJOINT RightElbow
\t\t\t{
\t\t\t\tOFFSET -30.00 0.00 0.00
\t\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\t\t\tJOINT RightWrist
\t\t\t\t{
\t\t\t\t\tOFFSET -25.00 0.00 0.00
\t\t\t\t\tCHANNELS 3 Xrotation Yrotation Zrotation
\t\t\t\t\tEnd Site
\t\t\t\t\t{
\t\t\t\t\t\tOFFSET -10.00 0.00 0.00
\t\t\t\t\t}
\t\t\t\t}
\t\t\t}
\t\t}
\t\tJOINT Head
\t\t{
\t\t\tOFFSET 0.00 30.00 0.00
\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\t\tEnd Site
\t\t\t{
\t\t\t\tOFFSET 0.00 12.00 0.00
\t\t\t}
\t\t}
\t}
}
MOTION
"""


def write_arm_bvh(path, n_frames=40, seed=0):
    """The arm skeleton above with smooth random motion (cm, degrees); returns the frames."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n_frames)[:, None]
    amplitude = rng.uniform(-60.0, 60.0, (1, 21))
    phase = rng.uniform(0.0, np.pi, (1, 21))
    frames = amplitude * np.sin(2 * np.pi * t + phase)
    frames[:, :3] = [5.0, 95.0, -3.0] + 10.0 * t * [1.0, 0.1, 0.5]  # the hips walk slowly
    text = ARM_BVH + f"Frames: {n_frames}\nFrame Time: 0.008333\n"
    text += "".join(" ".join(f"{v:.6f}" for v in row) + "\n" for row in frames)
    path.write_text(text, encoding="utf-8")
    return frames


DAMAGE_KINDS = [
    "empty file",
    "truncated line",
    "not a number",
    "missing file",
    "time not increasing",
    "too few frames",
]
"""The kinds of damage an archive loader must survive, one trial file at a time."""


def damage_csv(path, kind, *, row, column, keep):
    """Rewrite one comma-separated trial file with one kind of damage.

    ``row`` is the line of a data row (0-based; its time is in the first
    cell), ``column`` the cell that becomes text, and ``keep`` how many lines
    remain for "too few frames".
    """
    lines = path.read_text().splitlines()
    if kind == "empty file":
        path.write_text("")
    elif kind == "truncated line":
        path.write_text("\n".join([*lines[:-1], lines[-1][: len(lines[-1]) // 2]]))
    elif kind == "not a number":
        cells = lines[row].split(",")
        cells[column] = "n/a?"
        path.write_text("\n".join([*lines[:row], ",".join(cells), *lines[row + 1 :]]) + "\n")
    elif kind == "missing file":
        path.unlink()
    elif kind == "time not increasing":
        cells = lines[row + 1].split(",")
        cells[0] = lines[row - 1].split(",")[0]
        path.write_text("\n".join([*lines[: row + 1], ",".join(cells), *lines[row + 2 :]]) + "\n")
    elif kind == "too few frames":
        path.write_text("\n".join(lines[:keep]) + "\n")
    else:
        raise ValueError(f"no damage kind {kind!r}; the kinds are {DAMAGE_KINDS}")
