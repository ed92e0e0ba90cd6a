# The ATmega328P image (configured with cmake/avr-gcc.cmake): the same sources and flags
# as targets/avr/Makefile, ELF + Intel HEX + a size report; the build fails when the
# image is over its budget (flash 8 KB, static RAM 512 B) unless MT_CHECK_BUDGET is OFF.
enable_language(ASM)

set(MT_MCU atmega328p CACHE STRING "AVR device (-mmcu)")
set(MT_F_CPU 16000000UL CACHE STRING "CPU clock (F_CPU)")
set(MT_BAUD "" CACHE STRING "HC-05 data-mode baud built in (empty: the firmware's default)")
set(MT_ROBOT_ID "" CACHE STRING "robot id built in for an erased EEPROM (empty: 0)")
set(MT_FLASH_BUDGET 8192 CACHE STRING "flash budget in bytes (.text + .data)")
set(MT_RAM_BUDGET 512 CACHE STRING "static RAM budget in bytes (.data + .bss + .noinit)")
option(MT_CHECK_BUDGET "fail the build when the image is over budget" ON)

file(GLOB MT_AVR_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/targets/avr/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/targets/avr/*.S)
add_executable(mitotiani ${MT_AVR_SOURCES})
set_target_properties(mitotiani PROPERTIES SUFFIX ".elf" CXX_EXTENSIONS ON)  # gnu++14
target_compile_definitions(mitotiani PRIVATE F_CPU=${MT_F_CPU}
                           $<$<BOOL:${MT_BAUD}>:MT_BAUD=${MT_BAUD}UL>
                           $<$<BOOL:${MT_ROBOT_ID}>:MT_ROBOT_ID=${MT_ROBOT_ID}>)
# As the Makefile: -Os + LTO + -mrelax, no C++ runtime, no -mcall-prologues (it costs the
# control tick ~90 cycles per wheel step). LTO generates code at link time, so the link
# gets the same options.
set(MT_AVR_OPT -Os -flto -mrelax)
target_compile_options(mitotiani PRIVATE -mmcu=${MT_MCU}
  $<$<COMPILE_LANGUAGE:CXX>:${MT_AVR_OPT} -ffunction-sections -fdata-sections -fno-exceptions
                             -fno-rtti -fno-threadsafe-statics -Wall -Wextra -Werror>)
target_link_options(mitotiani PRIVATE -mmcu=${MT_MCU} ${MT_AVR_OPT} -Wl,--gc-sections)

add_custom_command(TARGET mitotiani POST_BUILD
  COMMAND ${MT_AVR_OBJCOPY} -O ihex -R .eeprom $<TARGET_FILE:mitotiani> mitotiani.hex
  COMMAND ${CMAKE_COMMAND} -DELF=$<TARGET_FILE:mitotiani> -DSIZE=${MT_AVR_SIZE}
          -DFLASH_BUDGET=${MT_FLASH_BUDGET} -DRAM_BUDGET=${MT_RAM_BUDGET} -DCHECK=${MT_CHECK_BUDGET}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/avr_size_check.cmake
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  BYPRODUCTS mitotiani.hex size.txt budget.txt
  COMMENT "mitotiani.hex and the size report")
