"""Paper 003's reactive tactile re-grasp (003_13855e38aa0055aa.txt), against typed interfaces only.

- `filters`: the offset (pre-strain) reference, the 3 x 3 isolated-taxel filter, contact.
- `correction`: row and column grids, the y / z shifts and beta, the stability check.
- `tool_move`: the correction as one relative arm move in the tool frame (sign conventions).
- `grasp`: `ReactiveGrasp` (Fig. 3) and the `NonReactiveGrasp` baseline, both -> `GraspReport`.
"""

from graspio.control.regrasp.config import GraspConfig
from graspio.control.regrasp.correction import (
    PITCH_MM,
    Correction,
    CorrectionAnalysis,
    Grid,
    PadGrids,
    Tolerances,
    analyse,
    compute_correction,
    is_stable,
    pad_grids,
)
from graspio.control.regrasp.errors import RegraspError, RegraspTimeoutError
from graspio.control.regrasp.filters import (
    FilterConfig,
    filter_frame,
    in_contact,
    reference_offset,
    remove_isolated_taxels,
    subtract_offset,
)
from graspio.control.regrasp.grasp import NonReactiveGrasp, ReactiveGrasp
from graspio.control.regrasp.report import GraspReport, Outcome, PadMaps, Stamp
from graspio.control.regrasp.tool_move import CorrectionLimits, ToolMove, tool_move

__all__ = [
    "PITCH_MM",
    "Correction",
    "CorrectionAnalysis",
    "CorrectionLimits",
    "FilterConfig",
    "GraspConfig",
    "GraspReport",
    "Grid",
    "NonReactiveGrasp",
    "Outcome",
    "PadGrids",
    "PadMaps",
    "ReactiveGrasp",
    "RegraspError",
    "RegraspTimeoutError",
    "Stamp",
    "Tolerances",
    "ToolMove",
    "analyse",
    "compute_correction",
    "filter_frame",
    "in_contact",
    "is_stable",
    "pad_grids",
    "reference_offset",
    "remove_isolated_taxels",
    "subtract_offset",
    "tool_move",
]
