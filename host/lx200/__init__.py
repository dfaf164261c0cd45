"""The LX200 face (INDI/KStars, Stellarium, SkySafari): session.py the command table, server.py the TCP server."""
