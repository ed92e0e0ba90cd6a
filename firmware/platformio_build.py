"""PlatformIO extra script (platformio.ini: `extra_scripts = pre:...`): the robot image's
sources, MCU, clock and flags from firmware/build.toml, the file the reference build
(mitotiani.firmware.build) reads, so both compile the same image. Needs PlatformIO on
Python 3.11+ (tomllib), as the rest of the project."""
import os
import tomllib

from SCons.Script import DefaultEnvironment

env = DefaultEnvironment()  # the project environment PlatformIO's builder set up
with open(os.path.join(env.subst("$PROJECT_DIR"), "firmware", "build.toml"), "rb") as f:
    avr = tomllib.load(f)["avr"]

env.Replace(
    BOARD_MCU=avr["mcu"], BOARD_F_CPU=avr["f_cpu"],  # the platform adds -mmcu and F_CPU from these
    SRC_FILTER=["-<*>"] + [f"+<{pattern}>" for pattern in avr["sources"]])
env.Append(CXXFLAGS=avr["optimize"] + avr["cxxflags"], LINKFLAGS=avr["optimize"] + avr["ldflags"])
if "BOARD" in env:  # a real board: what else reads its MCU and clock follows build.toml too
    env.BoardConfig().update("build.mcu", avr["mcu"])
    env.BoardConfig().update("build.f_cpu", avr["f_cpu"])
