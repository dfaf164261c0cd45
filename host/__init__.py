"""Host side (CPython): Modbus link, ASCOM Alpaca and LX200 bridges, tools."""
