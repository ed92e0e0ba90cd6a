; Timer0 overflow: g_clock_overflows (clock.cpp, assembler name mt_clock_overflows) + 1,
; ~977 times a second. In assembly because avr-gcc's handler saves r0, r1 and four
; registers for a 32-bit increment (~57 cycles); this one carries byte by byte and
; mostly stops after the first (~28 cycles).
#include <avr/io.h>

.section .text.mt_clock_isr, "ax", @progbits
.global TIMER0_OVF_vect
TIMER0_OVF_vect:
  push r24
  in r24, _SFR_IO_ADDR(SREG)
  push r24
  lds r24, mt_clock_overflows
  subi r24, 0xFF                ; +1; Z when it wrapped to 0: carry into the next byte
  sts mt_clock_overflows, r24
  brne 1f
  lds r24, mt_clock_overflows + 1
  subi r24, 0xFF
  sts mt_clock_overflows + 1, r24
  brne 1f
  lds r24, mt_clock_overflows + 2
  subi r24, 0xFF
  sts mt_clock_overflows + 2, r24
  brne 1f
  lds r24, mt_clock_overflows + 3
  subi r24, 0xFF
  sts mt_clock_overflows + 3, r24
1:
  pop r24
  out _SFR_IO_ADDR(SREG), r24
  pop r24
  reti
