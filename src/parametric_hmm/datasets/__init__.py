"""Movement data: the MovementSet container, the built-in table-top simulator, loaders."""

from .diagnostic import DiagnosticBaseline, diagnostic_baseline, diagnostic_feature
from .gaps import fill_gaps, missing_frames
from .lasa import LASA_SHAPES, load_lasa  # LASA loader, optional extra "lasa"
from .loaders import UNITS, load_c3d, load_csv, load_movements, load_numpy, load_table
from .movement_set import MovementSet
from .preprocessing import center_on, resample, trim_rest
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
    "KINDS",
    "LASA_SHAPES",
    "OBJECT_HEIGHT",
    "POINT_NAMES",
    "TABLE_REGION",
    "UNITS",
    "VR_POINTING_POINTS",
    "DiagnosticBaseline",
    "DroppedTrialsWarning",
    "HumanVariability",
    "MovementSet",
    "SessionMovement",
    "SessionRecording",
    "VRPointingParticipant",
    "center_on",
    "diagnostic_baseline",
    "diagnostic_feature",
    "fill_gaps",
    "load_c3d",
    "load_csv",
    "load_lasa",
    "load_movements",
    "load_numpy",
    "load_table",
    "load_vr_pointing",
    "load_vr_pointing_participants",
    "missing_frames",
    "paper_protocol",
    "resample",
    "rest_pose",
    "simulate_session",
    "simulate_table_top",
    "table_raster",
    "trim_rest",
    "vr_pointing_targets",
]
