"""Typed interfaces and frozen value types: what control code is written against.

Each kind of device has one `typing.Protocol` and value types with units in their field names,
one module per kind (core, gripper, hand, arm, i2c,
streams, ranging, kinematics and one kinematics module per hand), all re-exported here. Concrete
drivers satisfy them structurally; control imports only this package and
`graspio.drivers.errors`, so it runs the same on emulated and real ports.

The lifecycle follows ros2_control: ``open`` (the link is up, nothing moves) -> ``configure``
-> ``activate`` (motion commands accepted) -> ``deactivate`` (stopped, still readable) ->
``close`` (stopped, link down).
"""

from graspio.drivers.interfaces.arm import Arm, ArmLimits, ArmState, Frame, Pose
from graspio.drivers.interfaces.core import Clock, FaultInfo, Lifecycle, LifecycleState
from graspio.drivers.interfaces.gripper import (
    Gripper,
    GripperMotion,
    GripperState,
    MoveOutcome,
    MoveResult,
)
from graspio.drivers.interfaces.hand import (
    ALL_DIGITS,
    FINGERS,
    FingerState,
    Hand,
    HandDigit,
    HandState,
    SpreadState,
    TactilePad,
    Wrench,
)
from graspio.drivers.interfaces.i2c import (
    I2CBus,
)
from graspio.drivers.interfaces.kinematics import Frame3, HandKinematics, JawOpening
from graspio.drivers.interfaces.kinematics_2f85 import Robotiq2F85Kinematics
from graspio.drivers.interfaces.kinematics_bh8280 import BH8280Joints, BH8280Kinematics
from graspio.drivers.interfaces.kinematics_hande import HandEKinematics
from graspio.drivers.interfaces.ranging import (
    RangeReading,
    RangeSensor,
    RemodelProximitySample,
    RemodelRange,
    RemodelRangeStatus,
    RemodelTactileSample,
)
from graspio.drivers.interfaces.streams import (
    ProximityFinger,
    ProximitySample,
    ProximitySensor,
    StreamStats,
    TactilePadSensor,
    TactileSample,
)

# One enum for the VL6180X status codes, shared with the codec so the two cannot drift.
from graspio.protocols.vl6180x import RangeStatus

__all__ = [
    "ALL_DIGITS",
    "FINGERS",
    "Arm",
    "ArmLimits",
    "ArmState",
    "BH8280Joints",
    "BH8280Kinematics",
    "Clock",
    "FaultInfo",
    "FingerState",
    "Frame",
    "Frame3",
    "Gripper",
    "GripperMotion",
    "GripperState",
    "Hand",
    "HandDigit",
    "HandEKinematics",
    "HandKinematics",
    "HandState",
    "I2CBus",
    "JawOpening",
    "Lifecycle",
    "LifecycleState",
    "MoveOutcome",
    "MoveResult",
    "Pose",
    "ProximityFinger",
    "ProximitySample",
    "ProximitySensor",
    "RangeReading",
    "RangeSensor",
    "RangeStatus",
    "RemodelProximitySample",
    "RemodelRange",
    "RemodelRangeStatus",
    "RemodelTactileSample",
    "Robotiq2F85Kinematics",
    "SpreadState",
    "StreamStats",
    "TactilePad",
    "TactilePadSensor",
    "TactileSample",
    "Wrench",
]
