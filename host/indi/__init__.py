"""The INDI face: the mount (and later the cameras and the dome) as INDI devices (docs/indi.md)."""
