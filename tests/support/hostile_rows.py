"""The rows of the hostile-number tests (tests/drivers/test_hostile_numbers.py): one per
(driver, method, parameter) of every driver's public numbers.

A row names the driver (a key of the test's world of open devices), the call as
``method(parameter)``, the kind of value (a key of `hostile_values.STRATEGY`) and how to make the
call with one value. ``method`` is looked up on the driver's class (``client.`` on
`ModbusRtuClient`; ``__init__`` and the names in `hostile_values.target_of` as they read), so a
renamed method or parameter fails `test_every_row_names_a_real_parameter`.
"""

from __future__ import annotations

from graspio.drivers.barrett_hand import BarrettHand
from graspio.drivers.i2c_buspirate import BusPirateI2C
from graspio.drivers.i2c_usbiss import UsbIssI2C
from graspio.drivers.interfaces import HandDigit
from graspio.drivers.modbus_client import ModbusRtuClient
from graspio.drivers.proximity_board import ProximityBoard
from graspio.drivers.remodel import RemodelProximityFinger, RemodelTactileFinger
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads
from graspio.drivers.vl6180x import VL6180X, bring_up_sensors
from hostile_values import Row

F1 = HandDigit.F1
ROWS = [
    # Robotiq (and its Modbus client)
    Row("robotiq", "move_counts(position)", "int", lambda g, v: g.move_counts(v, wait=False)),
    Row("robotiq", "move_counts(speed)", "int", lambda g, v: g.move_counts(20, v, wait=False)),
    Row("robotiq", "move_counts(force)", "int", lambda g, v: g.move_counts(20, 9, v, wait=False)),
    Row(
        "robotiq", "move_counts(timeout_s)", "timeout", lambda g, v: g.move_counts(20, timeout_s=v)
    ),
    Row("robotiq", "move_mm(opening_mm)", "real", lambda g, v: g.move_mm(v, wait=False)),
    Row("robotiq", "move_mm(speed_mm_s)", "real", lambda g, v: g.move_mm(20.0, v, wait=False)),
    Row("robotiq", "move_mm(force_n)", "real", lambda g, v: g.move_mm(20.0, None, v, wait=False)),
    Row("robotiq", "tighten(force_n)", "real", lambda g, v: g.tighten(v)),
    Row("robotiq", "wait_for_motion(timeout_s)", "timeout", lambda g, v: g.wait_for_motion(v)),
    Row("robotiq", "activate(timeout_s)", "timeout", lambda g, v: g.activate(timeout_s=v)),
    Row("robotiq", "recover(timeout_s)", "timeout", lambda g, v: g.recover(timeout_s=v)),
    Row("robotiq", "auto_release(timeout_s)", "timeout", lambda g, v: g.auto_release(timeout_s=v)),
    Row("robotiq", "__init__(slave_id)", "int", lambda g, v: RobotiqGripper("x", slave_id=v)),
    Row("robotiq", "__init__(baudrate)", "int", lambda g, v: RobotiqGripper("x", baudrate=v)),
    Row("robotiq", "__init__(retries)", "int", lambda g, v: RobotiqGripper("x", retries=v)),
    Row(
        "robotiq",
        "__init__(response_timeout_s)",
        "timeout",
        lambda g, v: RobotiqGripper("x", response_timeout_s=v),
    ),
    Row(
        "robotiq",
        "__init__(activation_timeout_s)",
        "timeout",
        lambda g, v: RobotiqGripper("x", activation_timeout_s=v),
    ),
    Row("robotiq", "__init__(speed_mm_s)", "real", lambda g, v: RobotiqGripper("x", speed_mm_s=v)),
    Row("robotiq", "__init__(force_n)", "real", lambda g, v: RobotiqGripper("x", force_n=v)),
    Row(
        "robotiq",
        "client.read_registers(slave_id)",
        "int",
        lambda g, v: g._client.read_registers(v, 0x07D0, 3),
    ),
    Row(
        "robotiq",
        "client.read_registers(address)",
        "int",
        lambda g, v: g._client.read_registers(9, v, 3),
    ),
    Row(
        "robotiq",
        "client.read_registers(count)",
        "int",
        lambda g, v: g._client.read_registers(9, 0x07D0, v),
    ),
    Row(
        "robotiq",
        "client.write_registers(values)",
        "int",
        lambda g, v: g._client.write_registers(9, 0x03E8, (0, v, 0)),
    ),
    Row(
        "robotiq",
        "ModbusRtuClient(response_timeout_s)",
        "timeout",
        lambda g, v: ModbusRtuClient("x", response_timeout_s=v),
    ),
    # Barrett
    Row("barrett", "move_counts(count)", "int", lambda h, v: h.move_counts({F1: v}, wait=False)),
    Row(
        "barrett",
        "move_counts(velocity)",
        "int",
        lambda h, v: h.move_counts({F1: 1000}, velocity=v, wait=False),
    ),
    Row(
        "barrett",
        "move_counts(torque)",
        "int",
        lambda h, v: h.move_counts({F1: 1000}, torque=v, wait=False),
    ),
    Row(
        "barrett",
        "move_counts(timeout_s)",
        "timeout",
        lambda h, v: h.move_counts({F1: 1000}, timeout_s=v),
    ),
    Row("barrett", "move_rad(angle)", "real", lambda h, v: h.move_rad({F1: v}, wait=False)),
    Row(
        "barrett",
        "move_rad(velocity_rad_s)",
        "real",
        lambda h, v: h.move_rad({F1: 0.5}, velocity_rad_s=v, wait=False),
    ),
    Row(
        "barrett",
        "set_velocity_counts(v)",
        "signed-int",
        lambda h, v: h.set_velocity_counts({F1: v}),
    ),
    Row(
        "barrett",
        "set_velocity_counts(limit)",
        "int",
        lambda h, v: h.set_velocity_counts({F1: 10}, limit=v),
    ),
    Row(
        "barrett",
        "set_velocity_rad_s(v)",
        "signed-real",
        lambda h, v: h.set_velocity_rad_s({F1: v}),
    ),
    Row("barrett", "close_digits(velocity)", "int", lambda h, v: h.close_digits(velocity=v)),
    Row("barrett", "open_digits(torque)", "int", lambda h, v: h.open_digits(torque=v)),
    Row(
        "barrett",
        "wait_for_motion(timeout_s)",
        "timeout",
        lambda h, v: h.wait_for_motion(timeout_s=v),
    ),
    Row("barrett", "initialize(timeout_s)", "timeout", lambda h, v: h.initialize(v)),
    Row("barrett", "update(tactile_max_age_s)", "real", lambda h, v: h.update(tactile_max_age_s=v)),
    Row(
        "barrett",
        "__init__(reply_timeout_s)",
        "timeout",
        lambda h, v: BarrettHand(h._link.bus, reply_timeout_s=v),
    ),
    Row(
        "barrett",
        "__init__(torque_limit)",
        "int",
        lambda h, v: BarrettHand(h._link.bus, torque_limit=v),
    ),
    Row(
        "barrett", "__init__(queue_len)", "int", lambda h, v: BarrettHand(h._link.bus, queue_len=v)
    ),
    # Framed boards
    Row("proximity", "configure(finger_mask)", "int", lambda b, v: b.configure(finger_mask=v)),
    Row(
        "proximity",
        "configure(emitter_current)",
        "int",
        lambda b, v: b.configure(emitter_current=v),
    ),
    Row("proximity", "set_finger_mask(mask)", "int", lambda b, v: b.set_finger_mask(v)),
    Row("proximity", "set_emitter_current(value)", "int", lambda b, v: b.set_emitter_current(v)),
    Row("proximity", "activate(rate_hz)", "int", lambda b, v: b.activate(v)),
    Row("proximity", "set_rate(rate_hz)", "int", lambda b, v: b.set_rate(v)),
    Row("proximity", "read(timeout_s)", "real", lambda b, v: b.read(v)),
    Row("proximity", "__init__(rate_hz)", "int", lambda b, v: ProximityBoard("x", rate_hz=v)),
    Row(
        "proximity",
        "__init__(response_timeout_s)",
        "timeout",
        lambda b, v: ProximityBoard("x", response_timeout_s=v),
    ),
    Row(
        "proximity",
        "__init__(queue_frames)",
        "int",
        lambda b, v: ProximityBoard("x", queue_frames=v),
    ),
    Row("tactile-pads", "configure(pads_mask)", "int", lambda b, v: b.configure(pads_mask=v)),
    Row("tactile-pads", "set_pads_mask(mask)", "int", lambda b, v: b.set_pads_mask(v)),
    Row("tactile-pads", "activate(rate_hz)", "int", lambda b, v: b.activate(v)),
    Row(
        "tactile-pads",
        "__init__(idle_abandon_s)",
        "timeout",
        lambda b, v: TactilePads("x", idle_abandon_s=v),
    ),
    # REMODEL
    Row(
        "remodel-tactile",
        "__init__(open_timeout_s)",
        "timeout",
        lambda f, v: RemodelTactileFinger("x", open_timeout_s=v),
    ),
    Row(
        "remodel-tactile",
        "__init__(reply_timeout_s)",
        "timeout",
        lambda f, v: RemodelTactileFinger("x", reply_timeout_s=v),
    ),
    Row(
        "remodel-proximity",
        "__init__(expected_sensors)",
        "int",
        lambda f, v: RemodelProximityFinger("x", expected_sensors=v),
    ),
    Row(
        "remodel-proximity",
        "__init__(baudrate)",
        "int",
        lambda f, v: RemodelProximityFinger("x", baudrate=v),
    ),
    # VL6180X
    Row("vl6180x", "__init__(address)", "int", lambda s, v: VL6180X(s._bus, address=v)),
    Row("vl6180x", "__init__(timeout_s)", "timeout", lambda s, v: VL6180X(s._bus, timeout_s=v)),
    Row("vl6180x", "change_address(new_address)", "int", lambda s, v: s.change_address(v)),
    Row("vl6180x", "start_continuous(period_s)", "real", lambda s, v: s.start_continuous(v)),
    Row("vl6180x", "range_single_shot(timeout_s)", "timeout", lambda s, v: s.range_single_shot(v)),
    Row("vl6180x", "read_register(register)", "int", lambda s, v: s.read_register(v)),
    Row("vl6180x", "write_register(value)", "int", lambda s, v: s.write_register(0x0212, v)),
    Row(
        "vl6180x",
        "bring_up_sensors(address)",
        "int",
        lambda s, v: bring_up_sensors(s._bus, [("CE0", v)]),
    ),
    # I2C bridges
    Row("buspirate", "write(address)", "int", lambda b, v: b.write(v, b"\x00")),
    Row("buspirate", "read(count)", "int", lambda b, v: b.read(0x29, v)),
    Row("buspirate", "write_read(address)", "int", lambda b, v: b.write_read(v, b"\x00", 1)),
    Row("buspirate", "__init__(speed_khz)", "int", lambda b, v: BusPirateI2C("x", speed_khz=v)),
    Row("usb-iss", "write(address)", "int", lambda b, v: b.write(v, b"\x00")),
    Row("usb-iss", "write_read(count)", "int", lambda b, v: b.write_read(0x29, b"\x00", v)),
    Row(
        "usb-iss",
        "__init__(response_timeout_s)",
        "timeout",
        lambda b, v: UsbIssI2C("x", response_timeout_s=v),
    ),
    # Added with the None audit: the remaining public numbers of the same drivers.
    Row(
        "robotiq",
        "ModbusRtuClient(baudrate)",
        "int",
        lambda g, v: ModbusRtuClient("x", baudrate=v),
    ),
    Row("robotiq", "ModbusRtuClient(retries)", "int", lambda g, v: ModbusRtuClient("x", retries=v)),
    Row(
        "robotiq",
        "client.write_register(value)",
        "int",
        lambda g, v: g._client.write_register(9, 0x03E8, v),
    ),
    Row(
        "robotiq",
        "client.read_write_registers(read_count)",
        "int",
        lambda g, v: g._client.read_write_registers(9, 0x07D0, v, 0x03E8, (0, 0, 0)),
    ),
    Row(
        "proximity",
        "__init__(finger_mask)",
        "int",
        lambda b, v: ProximityBoard("x", finger_mask=v),
    ),
    Row(
        "proximity",
        "__init__(emitter_current)",
        "int",
        lambda b, v: ProximityBoard("x", emitter_current=v),
    ),
    Row("proximity", "__init__(baudrate)", "int", lambda b, v: ProximityBoard("x", baudrate=v)),
    Row(
        "proximity",
        "__init__(idle_abandon_s)",
        "timeout",
        lambda b, v: ProximityBoard("x", idle_abandon_s=v),
    ),
    Row("tactile-pads", "__init__(rate_hz)", "int", lambda b, v: TactilePads("x", rate_hz=v)),
    Row("tactile-pads", "__init__(pads_mask)", "int", lambda b, v: TactilePads("x", pads_mask=v)),
    Row(
        "tactile-pads",
        "__init__(queue_frames)",
        "int",
        lambda b, v: TactilePads("x", queue_frames=v),
    ),
    Row(
        "tactile-pads",
        "__init__(response_timeout_s)",
        "timeout",
        lambda b, v: TactilePads("x", response_timeout_s=v),
    ),
    Row(
        "remodel-tactile",
        "__init__(baudrate)",
        "int",
        lambda f, v: RemodelTactileFinger("x", baudrate=v),
    ),
    Row(
        "remodel-proximity",
        "__init__(reply_timeout_s)",
        "timeout",
        lambda f, v: RemodelProximityFinger("x", reply_timeout_s=v),
    ),
    Row(
        "remodel-proximity",
        "__init__(open_timeout_s)",
        "timeout",
        lambda f, v: RemodelProximityFinger("x", open_timeout_s=v),
    ),
    Row(
        "vl6180x",
        "__init__(poll_interval_s)",
        "timeout",
        lambda s, v: VL6180X(s._bus, poll_interval_s=v),
    ),
    Row("vl6180x", "read_register(size)", "int", lambda s, v: s.read_register(0x0212, v)),
    Row("vl6180x", "write_register(size)", "int", lambda s, v: s.write_register(0x0212, 1, v)),
    Row(
        "vl6180x",
        "bring_up_sensors(boot_s)",
        "real",
        lambda s, v: bring_up_sensors(s._bus, [("CE0", 0x30)], boot_s=v),
    ),
    Row(
        "vl6180x",
        "bring_up_sensors(timeout_s)",
        "timeout",
        lambda s, v: bring_up_sensors(s._bus, [("CE0", 0x30)], timeout_s=v),
    ),
    Row("buspirate", "__init__(baudrate)", "int", lambda b, v: BusPirateI2C("x", baudrate=v)),
    Row(
        "buspirate",
        "__init__(response_timeout_s)",
        "timeout",
        lambda b, v: BusPirateI2C("x", response_timeout_s=v),
    ),
    Row("usb-iss", "read(address)", "int", lambda b, v: b.read(v, 1)),
    Row("usb-iss", "read(count)", "int", lambda b, v: b.read(0x29, v)),
    Row("usb-iss", "__init__(speed_khz)", "int", lambda b, v: UsbIssI2C("x", speed_khz=v)),
]
