; The encoder interrupts: QuadratureEdges<int16_t, uint16_t>::update() (core/quadrature.h)
; in assembly, over the same fields (encoder_layout.h). Written by hand because avr-gcc's
; handlers save r0, r1 and every temporary it picks and widen the bit arithmetic to 16
; bits: ~85-110 cycles per edge in C against ~60-75 here, at up to ~7,500 edges per second.
; Each handler saves SREG and the two registers it uses, nothing else.
;
;   INT0   left A edge   left wheel only
;   INT1   right A edge  right wheel only
;   PCINT2 either B edge both wheels (the one whose levels did not change returns early)
#include <avr/io.h>

#include "board.h"
#include "encoder_layout.h"

#define LEFT mt_encoder_edges
#define RIGHT (mt_encoder_edges + MT_EDGES_SIZE)

; One decoder: pins = a register with the port's levels, r24/r25 scratch.
.macro EDGE pins, abit, bbit, base
  ; position = quadrature_position(A | B << 1) = (B << 1) | (A ^ B)
  ldi r25, 0
  sbrc \pins, \abit
  ldi r25, 1
  sbrc \pins, \bbit
  com r25                       ; B: 0 -> 3, 1 -> 2 in the low two bits
  andi r25, 3
  lds r24, \base + MT_EDGES_POSITION
  sts \base + MT_EDGES_POSITION, r25
  sub r25, r24
  andi r25, 3                   ; step: 0 none, 1 forward, 2 illegal, 3 backward
  breq 9f
  cpi r25, 2
  breq 8f
  lds r24, \base + MT_EDGES_COUNT
  cpi r25, 1                    ; (lds keeps the flags)
  lds r25, \base + MT_EDGES_COUNT + 1
  brne 7f
  subi r24, 0xFF                ; +1
  sbci r25, 0xFF
  rjmp 6f
7:
  subi r24, 1                   ; -1
  sbci r25, 0
6:
  sts \base + MT_EDGES_COUNT + 1, r25
  sts \base + MT_EDGES_COUNT, r24
  ; stamp = clock_ticks16_in_isr(): overflow count's low byte and TCNT0, counting an
  ; overflow that is pending (happened after this handler was entered)
  lds r25, mt_clock_overflows
  in r24, _SFR_IO_ADDR(TCNT0)
  sbis _SFR_IO_ADDR(TIFR0), TOV0
  rjmp 5f
  cpi r24, 0xFF
  breq 5f
  subi r25, 0xFF
5:
  sts \base + MT_EDGES_STAMP + 1, r25
  sts \base + MT_EDGES_STAMP, r24
  rjmp 9f
8:
  lds r24, \base + MT_EDGES_ERRORS  ; saturating error count
  cpi r24, 0xFF
  breq 9f
  subi r24, 0xFF
  sts \base + MT_EDGES_ERRORS, r24
9:
.endm

.macro PROLOGUE
  push r24
  in r24, _SFR_IO_ADDR(SREG)
  push r24
  push r25
.endm

.macro EPILOGUE
  pop r25
  pop r24
  out _SFR_IO_ADDR(SREG), r24
  pop r24
  reti
.endm

.section .text.mt_encoder_isr, "ax", @progbits

; One copy of each wheel's code: INT0 and PCINT2 enter the left wheel's with the T flag
; saying whether the right wheel follows (SREG, hence T, is restored on exit); INT1
; enters the right wheel's. Each wheel reads the port itself: a level newer than the
; one that raised the interrupt is a later edge that raises it again anyway.
.global INT1_vect
INT1_vect:
  PROLOGUE
  rjmp right_wheel

.global INT0_vect
INT0_vect:
  PROLOGUE
  clt                           ; left wheel only
  rjmp left_wheel

.global PCINT2_vect
PCINT2_vect:
  PROLOGUE
  set                           ; left, then right
left_wheel:
  in r24, _SFR_IO_ADDR(PIND)    ; the pins are read into r24 before it is scratch
  EDGE r24, MT_ENC_LEFT_A, MT_ENC_LEFT_B, LEFT
  brtc done
right_wheel:
  in r24, _SFR_IO_ADDR(PIND)
  EDGE r24, MT_ENC_RIGHT_A, MT_ENC_RIGHT_B, RIGHT
done:
  EPILOGUE
