"""Firmware version, reported in the boot banner and the status registers."""

VERSION = "0.1.0"
VERSION_CODE = 100          # major*10000 + minor*100 + patch
DATE = "2026-12-13"         # release date (ISO), reported by the LX200 face's :GVD#
