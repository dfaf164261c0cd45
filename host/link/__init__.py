"""Host side of the Modbus RTU link to a board (real or virtual)."""

from host.link.client import BoardClient, Status, AxisStatus  # noqa: F401
from host.link.errors import LinkError, CommandRefused, ModbusExceptionError  # noqa: F401
