; SipHash rounds on the ATmega328P: core/siphash.h's State::rounds for the AVR.
; avr-gcc keeps 64-bit words in memory and spills (~650 cycles a round, 1.2 KB); here a
; rotation by whole bytes is free (the bytes are loaded into rotated registers) and only
; the 1- and 3-bit remainders cost shifts: ~400 cycles a round in ~0.5 KB.
;
; void mt_sip_rounds(uint8_t* v, uint8_t n): n SipRounds on v0..v3, 8 bytes each,
; little-endian, at v[0], v[8], v[16], v[24].
; Registers: A = r18..r25 (the word added to), B = r2..r9 (the word rotated; call-saved,
; so pushed), r26 scratch, r27 the count, Z the state.

#define A 18
#define B 2

; reg[base + ((i + rot) & 7)] = mem[Z + off + i]: the word, rotated left by rot bytes
.macro ldw base, off, rot
  .irp i,0,1,2,3,4,5,6,7
  ldd (\base + ((\i + \rot) & 7)), Z + (\off + \i)
  .endr
.endm

; mem[Z + off + ((i + rot) & 7)] = reg[base + i]: stored rotated left by rot bytes
.macro stw base, off, rot
  .irp i,0,1,2,3,4,5,6,7
  std Z + (\off + ((\i + \rot) & 7)), (\base + \i)
  .endr
.endm

; A += B, where B holds its word rotated left by rot bytes
.macro addw rot
  add A, (B + (\rot & 7))
  .irp i,1,2,3,4,5,6,7
  adc (A + \i), (B + ((\i + \rot) & 7))
  .endr
.endm

.macro eorw  ; B ^= A
  .irp i,0,1,2,3,4,5,6,7
  eor (B + \i), (A + \i)
  .endr
.endm

.macro rotr1  ; B >>>= 1
  mov r26, B
  lsr r26
  .irp i,7,6,5,4,3,2,1,0
  ror (B + \i)
  .endr
.endm

.macro rotl1  ; B <<<= 1
  mov r26, (B + 7)
  lsl r26
  .irp i,0,1,2,3,4,5,6,7
  rol (B + \i)
  .endr
.endm

; X += Y; Y <<<= 8 * q (then the bit remainder); Y ^= X; X <<<= 8 * xq
.macro step x, y, q, xq, bits
  ldw A, \x, 0
  ldw B, \y, \q
  addw \q
  \bits
  eorw
  stw B, \y, 0
  stw A, \x, \xq
.endm

.macro rotr3
  rotr1
  rotr1
  rotr1
.endm
.macro none
.endm

  .section .text.mt_sip_rounds, "ax", @progbits
  .global mt_sip_rounds
  .type mt_sip_rounds, @function
mt_sip_rounds:
  .irp r,2,3,4,5,6,7,8,9
  push \r
  .endr
  movw r30, r24
  mov r27, r22
  tst r27
  brne 1f
  rjmp 2f  ; n == 0 (out of a branch's reach)
1:
  step 0, 8, 2, 4, rotr3    ; v0 += v1; v1 <<<= 13; v1 ^= v0; v0 <<<= 32
  step 16, 24, 2, 0, none   ; v2 += v3; v3 <<<= 16; v3 ^= v2
  step 0, 24, 3, 0, rotr3   ; v0 += v3; v3 <<<= 21; v3 ^= v0
  step 16, 8, 2, 4, rotl1   ; v2 += v1; v1 <<<= 17; v1 ^= v2; v2 <<<= 32
  dec r27
  breq 2f
  rjmp 1b
2:
  .irp r,9,8,7,6,5,4,3,2
  pop \r
  .endr
  ret
  .size mt_sip_rounds, .-mt_sip_rounds
