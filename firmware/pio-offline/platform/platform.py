"""PlatformIO platform class of the offline AVR platform (no packages to install)."""

from platformio.public import PlatformBase


class IpamavrPlatform(PlatformBase):
    """Everything comes from the system toolchain; see builder/main.py."""
