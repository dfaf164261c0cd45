"""The dome slaved to the telescope: slit geometry and few-speed motor planning (docs/dome.md)."""
