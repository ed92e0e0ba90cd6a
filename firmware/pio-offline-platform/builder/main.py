# SCons build script of the offline platform: the same compiler and flags as
# firmware/targets/avr/Makefile, with the system avr-gcc, producing firmware.elf/.hex.
from SCons.Script import AlwaysBuild, Builder, Default, DefaultEnvironment

env = DefaultEnvironment()
mcu = env.GetProjectOption("board_build.mcu", "atmega328p")
f_cpu = env.GetProjectOption("board_build.f_cpu", "16000000UL")

env.Replace(
    AR="avr-gcc-ar", AS="avr-gcc", CC="avr-gcc", CXX="avr-g++", GDB="avr-gdb",
    OBJCOPY="avr-objcopy", RANLIB="avr-gcc-ranlib", SIZETOOL="avr-size", LINK="avr-g++",
    PROGNAME="firmware", PROGSUFFIX=".elf",
    SIZEPROGREGEXP=r"^(?:\.text|\.data|\.bootloader)\s+(\d+).*",
    SIZEDATAREGEXP=r"^(?:\.data|\.bss|\.noinit)\s+(\d+).*",
    SIZECHECKCMD="$SIZETOOL -A -d $TARGET",
)
common = ["-mmcu=%s" % mcu, "-Os", "-flto", "-mrelax"]  # as firmware/targets/avr/Makefile
env.Append(
    CPPDEFINES=[("F_CPU", f_cpu)],
    CCFLAGS=common + ["-ffunction-sections", "-fdata-sections", "-Wall", "-Wextra", "-Werror"],
    CXXFLAGS=["-std=gnu++14", "-fno-exceptions", "-fno-rtti", "-fno-threadsafe-statics"],
    # .S sources (the encoder interrupts) are preprocessed with ASPPFLAGS, not CCFLAGS
    ASPPFLAGS=["-mmcu=%s" % mcu, "-x", "assembler-with-cpp"],
    LINKFLAGS=common + ["-Wl,--gc-sections"],
    BUILDERS=dict(ElfToHex=Builder(
        action=env.VerboseAction("$OBJCOPY -O ihex -R .eeprom $SOURCES $TARGET", "Building $TARGET"),
        suffix=".hex")),
)

target_elf = env.BuildProgram()
target_hex = env.ElfToHex("$BUILD_DIR/${PROGNAME}", target_elf)
env.AddPostAction(target_elf, env.VerboseAction("$SIZECHECKCMD", "Checking size $PIOMAINPROG"))
AlwaysBuild(env.Alias("size", target_elf, env.VerboseAction("$SIZETOOL -A -d $SOURCES", "Size")))
Default([target_hex])
