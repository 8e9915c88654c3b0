"""Movement data: the MovementSet container, the built-in table-top simulator, loaders."""

from ..preprocessing.gaps import fill_gaps, missing_frames
from ..preprocessing.resampling import center_on, resample, trim_rest
from .diagnostic import DiagnosticBaseline, diagnostic_baseline, diagnostic_feature
from .formats import (
    OPENPOSE_PARTS,
    UNITS,
    FormatError,
    load_bvh,
    load_c3d,
    load_csv,
    load_numpy,
    load_openpose,
    load_qualisys_tsv,
    load_trc,
    load_vicon_csv,
    save_c3d,
    save_trc,
)
from .keypoints import (
    HAND_21,
    MEDIAPIPE_LANDMARKS,
    MEDIAPIPE_POSE_33,
    OPENPOSE_BODY_25,
    from_mediapipe,
)
from .lasa import LASA_SHAPES, load_lasa  # LASA loader, optional extra "lasa"
from .loaders import FORMATS, detect_format, load_movements, load_sequence, load_table
from .movement_set import MovementSet
from .reach_to_grasp import REACH_TO_GRASP_EDGES, load_reach_to_grasp
from .session import SessionMovement, SessionRecording, simulate_session
from .simulator import (
    KINDS,
    OBJECT_HEIGHT,
    POINT_NAMES,
    TABLE_REGION,
    HumanVariability,
    paper_protocol,
    rest_pose,
    simulate_table_top,
    table_raster,
)
from .vr_pointing import (
    VR_POINTING_POINTS,
    DroppedTrialsWarning,
    VRPointingParticipant,
    load_vr_pointing,
    load_vr_pointing_participants,
    vr_pointing_targets,
)

__all__ = [
    "FORMATS",
    "HAND_21",
    "KINDS",
    "LASA_SHAPES",
    "MEDIAPIPE_LANDMARKS",
    "MEDIAPIPE_POSE_33",
    "OBJECT_HEIGHT",
    "OPENPOSE_BODY_25",
    "OPENPOSE_PARTS",
    "POINT_NAMES",
    "REACH_TO_GRASP_EDGES",
    "TABLE_REGION",
    "UNITS",
    "VR_POINTING_POINTS",
    "DiagnosticBaseline",
    "DroppedTrialsWarning",
    "FormatError",
    "HumanVariability",
    "MovementSet",
    "SessionMovement",
    "SessionRecording",
    "VRPointingParticipant",
    "center_on",
    "detect_format",
    "diagnostic_baseline",
    "diagnostic_feature",
    "fill_gaps",
    "from_mediapipe",
    "load_bvh",
    "load_c3d",
    "load_csv",
    "load_lasa",
    "load_movements",
    "load_numpy",
    "load_openpose",
    "load_qualisys_tsv",
    "load_reach_to_grasp",
    "load_sequence",
    "load_table",
    "load_trc",
    "load_vicon_csv",
    "load_vr_pointing",
    "load_vr_pointing_participants",
    "missing_frames",
    "paper_protocol",
    "resample",
    "rest_pose",
    "save_c3d",
    "save_trc",
    "simulate_session",
    "simulate_table_top",
    "table_raster",
    "trim_rest",
    "vr_pointing_targets",
]
