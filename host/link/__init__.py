"""Host side of the Modbus RTU link to a board (real or virtual)."""

from host.link.client import AxisStatus, BoardClient, Status  # noqa: F401  (re-exported: imported from here)
from host.link.errors import CommandRefused, LinkError, ModbusExceptionError  # noqa: F401  (re-exported: imported from here)
