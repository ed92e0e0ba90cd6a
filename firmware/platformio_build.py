"""PlatformIO extra script (platformio.ini: `extra_scripts = pre:...`): the robot image's
sources, MCU, clock and flags from firmware/build.toml, the file the reference build
(mitotiani.firmware.build) reads, so both compile the same image."""
import os
import tomllib

Import("env")  # noqa: F821 - SCons provides it

with open(os.path.join(env.subst("$PROJECT_DIR"), "firmware", "build.toml"), "rb") as f:  # noqa: F821
    avr = tomllib.load(f)["avr"]

env.Replace(  # noqa: F821
    BOARD_MCU=avr["mcu"], BOARD_F_CPU=avr["f_cpu"],  # the platform adds -mmcu and F_CPU from these
    SRC_FILTER=["-<*>"] + ["+<%s>" % pattern for pattern in avr["sources"]])
env.Append(CXXFLAGS=avr["optimize"] + avr["cxxflags"], LINKFLAGS=avr["optimize"] + avr["ldflags"])  # noqa: F821
if "BOARD" in env:  # noqa: F821 - a real board: its upload options and size check follow too
    board = env.BoardConfig()  # noqa: F821
    for key, value in (("build.mcu", avr["mcu"]), ("build.f_cpu", avr["f_cpu"]),
                       ("upload.maximum_size", avr["flash_budget"]),
                       ("upload.maximum_ram_size", avr["ram_budget"])):
        board.update(key, value)
