"""ASCOM Alpaca telescope bridge and the LX200 server beside it."""
