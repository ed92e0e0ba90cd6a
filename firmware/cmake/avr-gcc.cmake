# CMake toolchain file for the ATmega328P image with Debian's gcc-avr/avr-libc:
#
#   cmake -S firmware -B build/firmware/avr-cmake -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/avr-gcc.cmake
#   cmake --build build/firmware/avr-cmake     -> mitotiani.elf, mitotiani.hex, size report
#
# (apt install gcc-avr avr-libc binutils-avr). The firmware project then builds the AVR
# image instead of the host targets (cmake/avr_image.cmake).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR avr)

find_program(MT_AVR_GXX avr-g++)
find_program(MT_AVR_GCC avr-gcc)
if(NOT MT_AVR_GXX OR NOT MT_AVR_GCC)
  message(FATAL_ERROR "avr-g++/avr-gcc not found on PATH: install gcc-avr and avr-libc "
                      "(Debian: apt install gcc-avr avr-libc binutils-avr)")
endif()
set(CMAKE_CXX_COMPILER ${MT_AVR_GXX})
set(CMAKE_C_COMPILER ${MT_AVR_GCC})
set(CMAKE_ASM_COMPILER ${MT_AVR_GCC})
find_program(MT_AVR_OBJCOPY avr-objcopy REQUIRED)
find_program(MT_AVR_SIZE avr-size REQUIRED)

# No host libraries or programs for the target; test programs cannot be linked without
# the startup code's device options, so compiler checks build static libraries.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
