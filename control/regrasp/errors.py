"""The re-grasp controller's own errors, in graspio's tree (003_13855e38aa0055aa.txt).

Device timeouts raised by the drivers (`DeviceTimeoutError`) and gripper faults
(`DeviceFaultError`) pass through unchanged; these are for what the sequence itself waited on.
"""

from __future__ import annotations

from graspio.drivers.errors import DeviceTimeoutError, GraspioError


class RegraspError(GraspioError):
    """The grasp sequence could not go on."""


class RegraspTimeoutError(RegraspError, DeviceTimeoutError):
    """Something the sequence waited for (frames of both pads, contact, the jaws at rest) did
    not happen within its configured bound. Also a `DeviceTimeoutError` and a `TimeoutError`."""
