/* The SIL library's fleet call: one C call runs robots of a simulated world through one
 * control period, as mt_sil_uart_write, mt_sil_advance, mt_sil_outputs and
 * mt_sil_uart_read would robot by robot (the same results), without four foreign calls
 * per robot per period. SIL only: the PIL harness is driven robot by robot (its advance
 * checks the emulated core after every call).
 */
#ifndef MITOTIANI_SIL_FLEET_H_
#define MITOTIANI_SIL_FLEET_H_

#include <stdint.h>

#include "mitotiani_sil.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The fleet's arrays, robot i's entry at [i], set up once by the caller. */
typedef struct {
  mt_sil* const* robots;      /* NULL entries are skipped */
  const uint32_t* t_us;       /* the clock each robot runs to */
  const uint8_t* const* rx;   /* bytes arriving at its UART first (mt_sil_uart_write) */
  uint32_t* rx_len;           /* in: how many; out: how many its receive buffer took */
  float* duty;                /* (left, right) pairs: its duties after the run */
  uint8_t* tx;                /* tx_cap bytes per robot: what it transmitted */
  uint32_t* tx_len;           /* out: how many (== tx_cap: more may wait, mt_sil_uart_read) */
  uint64_t* ticks;            /* increased by the control ticks it ran */
  uint32_t tx_cap;
} mt_sil_fleet;

/* Robots first .. first + count - 1 in turn: uart_write(rx), advance(t_us, its edges
 * edges[edge_starts[i]] .. edges[edge_starts[i + 1] - 1]), outputs(duty), uart_read(tx).
 * Returns the bytes they transmitted, all together. */
MT_SIL_API uint32_t mt_sil_run(const mt_sil_fleet* fleet, const mt_sil_edge* edges,
                               const intptr_t* edge_starts, uint32_t first, uint32_t count);

#ifdef __cplusplus
}
#endif

#endif /* MITOTIANI_SIL_FLEET_H_ */
