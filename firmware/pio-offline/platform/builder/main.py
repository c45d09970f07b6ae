"""SCons script of the offline AVR platform: the system avr-gcc, avr-libc, binutils.

Builds $PROGNAME.elf and .hex with the flags the official atmelavr platform
uses for bare-metal C (size-optimised, LTO, unused sections dropped), prints
the memory use, and can upload with a system avrdude.
"""

from os.path import join

from SCons.Script import AlwaysBuild, Builder, Default, DefaultEnvironment

env = DefaultEnvironment()
board = env.BoardConfig()
mcu = board.get("build.mcu")

env.Replace(
    AR="avr-gcc-ar",
    AS="avr-gcc",
    CC="avr-gcc",
    CXX="avr-g++",
    OBJCOPY="avr-objcopy",
    RANLIB="avr-gcc-ranlib",
    SIZETOOL="avr-size",
    ARFLAGS=["rc"],
    PROGSUFFIX=".elf",
    SIZECHECKCMD="$SIZETOOL -A -d $SOURCES",
    SIZEPROGREGEXP=r"^(?:\.text|\.data)\s+(\d+).*",
    SIZEDATAREGEXP=r"^(?:\.data|\.bss|\.noinit)\s+(\d+).*",
    UPLOADER="avrdude",
    UPLOADCMD=(
        "$UPLOADER -p $BOARD_MCU -c $UPLOAD_PROTOCOL -P $UPLOAD_PORT -b $UPLOAD_SPEED "
        "-D -U flash:w:$SOURCES:i"
    ),
)
env.Append(
    ASFLAGS=["-x", "assembler-with-cpp"],
    CCFLAGS=["-Os", "-ffunction-sections", "-fdata-sections", "-flto", f"-mmcu={mcu}"],
    CPPDEFINES=[("F_CPU", "$BOARD_F_CPU")],
    LINKFLAGS=["-Os", f"-mmcu={mcu}", "-Wl,--gc-sections", "-flto", "-fuse-linker-plugin"],
    BUILDERS={
        "ElfToHex": Builder(
            action=env.VerboseAction(
                "$OBJCOPY -O ihex -R .eeprom $SOURCES $TARGET", "Building $TARGET"
            ),
            suffix=".hex",
        )
    },
)

program = env.BuildProgram()
firmware_hex = env.ElfToHex(join("$BUILD_DIR", "${PROGNAME}"), program)
size_check = env.Alias("checkprogsize", program)
AlwaysBuild(size_check)
upload = env.Alias(
    "upload",
    firmware_hex,
    [
        env.VerboseAction(env.AutodetectUploadPort, "Looking for upload port..."),
        env.VerboseAction("$UPLOADCMD", "Uploading $SOURCE"),
    ],
)
AlwaysBuild(upload)
Default([firmware_hex, size_check])
