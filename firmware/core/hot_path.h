// Compiler hints for the control tick on the AVR. The image is built with -Os to fit
// its flash budget, but -Os turns the tick's arithmetic into calls and shift loops; the
// tick alone (one function per wheel) is compiled with -O2, and the small functions it
// uses are forced inline into it so they get -O2 too. Elsewhere (host builds) these
// are plain inline functions.
#pragma once

#if defined(__AVR__)
#define MT_HOT_FUNCTION __attribute__((noinline, optimize("O2")))
#define MT_HOT_INLINE inline __attribute__((always_inline))
#else
#define MT_HOT_FUNCTION __attribute__((noinline))
#define MT_HOT_INLINE inline
#endif

// A function the PIL harness finds by name (its entry or return is a probe).
#define MT_NOINLINE __attribute__((noinline))
