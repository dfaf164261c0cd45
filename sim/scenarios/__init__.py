"""Simulated studies: the commissioning procedures of host/tools run on the virtual board.

Each scenario makes at the simulated mount the measurement an observer makes at the
telescope, and hands it to the same host analysis (host/tools) a real run's files go
to, so the two cannot drift apart; host/ never imports them (tests/host/test_import_rules.py).
Run them with ``python -m sim.scenarios <name> --help``.
"""
