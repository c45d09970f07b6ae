"""Host toolchain for an iPAM jumping rig: dataset, calibration, table, firmware, rig."""

__version__ = "0.1.0"
