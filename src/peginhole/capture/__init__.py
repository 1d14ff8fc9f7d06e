"""Motion-capture files: readers for C3D, Motive CSV, Nexus CSV and the project's CSV.

``read_capture(path)`` returns a :class:`MarkerCapture` (marker trajectories in metres,
NaN where unseen); ``label_map`` picks the peg and hole markers out of it;
``convert`` turns recordings into raw demonstrations; ``rigid_body_poses`` and
``check_rigid_fit`` read Motive's rigid-body poses and check the project's fit
against them.
"""

from peginhole.capture.common import MarkerCapture
from peginhole.capture.fit_check import RigidFitCheck, check_rigid_fit
from peginhole.capture.motive import RigidBodyTrack, rigid_body_poses
from peginhole.capture.read import FORMATS, detect_format, read_capture

__all__ = [
    "FORMATS",
    "MarkerCapture",
    "RigidBodyTrack",
    "RigidFitCheck",
    "check_rigid_fit",
    "detect_format",
    "read_capture",
    "rigid_body_poses",
]
