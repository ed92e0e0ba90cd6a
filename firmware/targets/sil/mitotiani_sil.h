/* Mitotiani firmware core as a C-ABI shared library (software in the loop).
 *
 * One mt_sil per robot, any number per process, no globals; the ABI is fixed by
 * docs/architecture.md (the PIL harness exposes the same functions as mt_pil_*).
 *
 * Time: t_us counts microseconds since create/reset, 32-bit (wraps after ~71 min, as
 * on the MCU). Encoder edges: ab = A | (B << 1); forward (positive count, positive
 * wheel speed) is A leading B: 00 -> 01 -> 11 -> 10 -> 00; 937.5 counts per wheel
 * revolution (x4 decoding of 12 counts per motor revolution, 78.125:1 gearbox).
 * Wheels: 0 = left, 1 = right. Both encoders start at ab = 00 at reset.
 *
 * UART: mt_sil_uart_write queues bytes for the firmware (256-byte receive buffer: the
 * return value says how many fit); they are processed at the start of the next
 * mt_sil_advance, at the current time, and then at every scheduler slot. Replies are
 * read with mt_sil_uart_read (4 KiB transmit buffer; when full, frames are dropped
 * whole, as on the MCU). Link pacing (baud, latency, loss) is the simulator's job.
 *
 * telemetry.stack_free is 0 in SIL: the host has no painted stack to measure.
 */
#ifndef MITOTIANI_SIL_H_
#define MITOTIANI_SIL_H_

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define MT_SIL_API __declspec(dllexport)
#else
#define MT_SIL_API __attribute__((visibility("default")))
#endif

#define MT_SIL_ABI_VERSION 1u

typedef struct mt_sil mt_sil;

/* Encoder pin levels: the new A/B levels of one wheel at time t_us (bit0 = A, bit1 = B). */
typedef struct {
  uint32_t t_us;
  uint8_t wheel;
  uint8_t ab;
  uint8_t pad[2];
} mt_sil_edge;

MT_SIL_API uint32_t mt_sil_abi_version(void);
/* A robot with the test key 00 01 .. 0f (what the host uses when a robot has no key). */
MT_SIL_API mt_sil* mt_sil_create(uint8_t robot_id);
/* A robot with its own 128-bit MAC key (its EEPROM key on the MCU); kept across resets. */
MT_SIL_API mt_sil* mt_sil_create_with_key(uint8_t robot_id, const uint8_t key[16]);
MT_SIL_API void mt_sil_destroy(mt_sil* s);
/* Power cycle: time back to 0, encoders to 00, buffers emptied, motors off until a new
 * handshake. */
MT_SIL_API void mt_sil_reset(mt_sil* s);
/* Run the firmware up to t_us, applying edges (sorted by time, t <= t_us; later ones
 * are ignored) at their times; the scheduler's slots run inside as on the MCU.
 * Returns the number of control ticks run. */
MT_SIL_API uint32_t mt_sil_advance(mt_sil* s, uint32_t t_us, const mt_sil_edge* edges, uint32_t n);
/* H-bridge view: signed duty in [-1, 1] (PWM duty, sign from the direction pin). */
MT_SIL_API void mt_sil_outputs(const mt_sil* s, float* duty_left, float* duty_right);
MT_SIL_API uint32_t mt_sil_uart_write(mt_sil* s, const uint8_t* data, uint32_t n);
MT_SIL_API uint32_t mt_sil_uart_read(mt_sil* s, uint8_t* out, uint32_t cap);

#ifdef __cplusplus
}
#endif

#endif /* MITOTIANI_SIL_H_ */
