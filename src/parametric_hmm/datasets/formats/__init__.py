"""One module per file format; :mod:`parametric_hmm.datasets.loaders` picks among them."""

from ._common import UNITS, FormatError
from .bvh import load_bvh
from .c3d import load_c3d, save_c3d
from .columns_csv import load_csv
from .numpy_files import load_numpy
from .openpose import OPENPOSE_PARTS, load_openpose
from .qualisys_tsv import load_qualisys_tsv
from .trc import load_trc, save_trc
from .vicon_csv import load_vicon_csv

__all__ = [
    "OPENPOSE_PARTS",
    "UNITS",
    "FormatError",
    "load_bvh",
    "load_c3d",
    "load_csv",
    "load_numpy",
    "load_openpose",
    "load_qualisys_tsv",
    "load_trc",
    "load_vicon_csv",
    "save_c3d",
    "save_trc",
]
