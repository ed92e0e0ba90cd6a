# SCons build script of the offline platform: the system avr-gcc toolchain, and what the
# standard atmelavr platform adds for a bare-metal board (-mmcu, F_CPU, the HEX file).
# The project's sources and flags come from firmware/platformio_build.py (build.toml).
from SCons.Script import AlwaysBuild, Builder, Default, DefaultEnvironment

env = DefaultEnvironment()
env.Replace(
    AR="avr-gcc-ar", AS="avr-gcc", CC="avr-gcc", CXX="avr-g++", GDB="avr-gdb",
    OBJCOPY="avr-objcopy", RANLIB="avr-gcc-ranlib", SIZETOOL="avr-size", LINK="avr-g++",
    PROGNAME="firmware", PROGSUFFIX=".elf",
    SIZEPROGREGEXP=r"^(?:\.text|\.data|\.bootloader)\s+(\d+).*",
    SIZEDATAREGEXP=r"^(?:\.data|\.bss|\.noinit)\s+(\d+).*",
    SIZECHECKCMD="$SIZETOOL -A -d $TARGET",
)
env.Append(
    CPPDEFINES=[("F_CPU", "$BOARD_F_CPU")],
    CXXFLAGS=["-mmcu=$BOARD_MCU"],
    # .S sources (the interrupt handlers) are preprocessed with ASPPFLAGS, not CXXFLAGS
    ASPPFLAGS=["-mmcu=$BOARD_MCU", "-x", "assembler-with-cpp"],
    LINKFLAGS=["-mmcu=$BOARD_MCU"],
    BUILDERS=dict(ElfToHex=Builder(
        action=env.VerboseAction("$OBJCOPY -O ihex -R .eeprom $SOURCES $TARGET", "Building $TARGET"),
        suffix=".hex")),
)

target_elf = env.BuildProgram()
target_hex = env.ElfToHex("$BUILD_DIR/${PROGNAME}", target_elf)
env.AddPostAction(target_elf, env.VerboseAction("$SIZECHECKCMD", "Checking size $PIOMAINPROG"))
AlwaysBuild(env.Alias("size", target_elf, env.VerboseAction("$SIZETOOL -A -d $SOURCES", "Size")))
Default([target_hex])
