/* Test scaffolding only (never shipped): a tiny firmware with the SIL C ABI, so that the
 * world, the ctypes backend and the link can be tested before the real SIL library exists.
 * It decodes quadrature edges, runs a PI + feed-forward speed loop per wheel at 100 Hz,
 * accepts COBS frames [hdr][id][seq][payload][crc16] for hello (id 1) and setpoint (id 3),
 * stops the motors after 300 ms without a setpoint, and sends one byte per tick (the low
 * byte of the tick count) so that robot-to-host traffic exists. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct { uint32_t t_us; uint8_t wheel; uint8_t ab; uint8_t pad[2]; } mt_sil_edge;

typedef struct mt_sil {
  uint32_t now_us, next_tick_us, last_setpoint_us, ticks;
  int32_t count[2], last_count[2];
  uint8_t pos[2];
  float target[2], integ[2], duty[2];
  int handshake, enabled;
  uint8_t rx[64]; uint32_t rx_n;
  uint8_t tx[256]; uint32_t tx_n;
} mt_sil;

static const float RAD_PER_COUNT = 6.283185307f / 937.5f;

uint32_t mt_sil_abi_version(void) { return 1; }
mt_sil* mt_sil_create(uint8_t id) { (void)id; mt_sil* s = calloc(1, sizeof *s); s->next_tick_us = 10000; return s; }
void mt_sil_destroy(mt_sil* s) { free(s); }
void mt_sil_reset(mt_sil* s) { memset(s, 0, sizeof *s); s->next_tick_us = 10000; }

static uint8_t gray_pos(uint8_t ab) { uint8_t a = ab & 1, b = (ab >> 1) & 1; return (uint8_t)((b << 1) | (a ^ b)); }

static void frame(mt_sil* s) {
  uint8_t out[64]; uint32_t n = 0, i = 0;
  while (i < s->rx_n) {               /* COBS decode */
    uint8_t code = s->rx[i++];
    for (uint8_t k = 1; k < code && i < s->rx_n; ++k) out[n++] = s->rx[i++];
    if (code < 0xFF && i < s->rx_n) out[n++] = 0;
  }
  if (n < 5) return;
  if (out[1] == 1) s->handshake = 1;
  if (out[1] == 3 && n >= 9 && s->handshake) {
    s->target[0] = (int16_t)(out[3] | out[4] << 8) * 0.001f;
    s->target[1] = (int16_t)(out[5] | out[6] << 8) * 0.001f;
    s->enabled = 1;
    s->last_setpoint_us = s->now_us;
  }
}

uint32_t mt_sil_uart_write(mt_sil* s, const uint8_t* d, uint32_t n) {
  for (uint32_t i = 0; i < n; ++i) {
    if (d[i] == 0) { frame(s); s->rx_n = 0; }
    else if (s->rx_n < sizeof s->rx) s->rx[s->rx_n++] = d[i];
  }
  return n;
}

uint32_t mt_sil_uart_read(mt_sil* s, uint8_t* out, uint32_t cap) {
  uint32_t n = s->tx_n < cap ? s->tx_n : cap;
  memcpy(out, s->tx, n);
  memmove(s->tx, s->tx + n, s->tx_n - n);
  s->tx_n -= n;
  return n;
}

static void tick(mt_sil* s) {
  if (s->enabled && s->now_us - s->last_setpoint_us > 300000u) s->enabled = 0;
  for (int w = 0; w < 2; ++w) {
    float speed = (s->count[w] - s->last_count[w]) * RAD_PER_COUNT / 0.01f;
    s->last_count[w] = s->count[w];
    if (!s->enabled) { s->duty[w] = 0; s->integ[w] = 0; continue; }
    float e = s->target[w] - speed;
    s->integ[w] += 0.9f * e * 0.01f;
    float u = 0.053f * s->target[w] + 0.06f * e + s->integ[w];
    s->duty[w] = u > 1 ? 1 : (u < -1 ? -1 : u);
  }
  s->ticks++;
  if (s->tx_n < sizeof s->tx) s->tx[s->tx_n++] = (uint8_t)s->ticks;
}

uint32_t mt_sil_advance(mt_sil* s, uint32_t t_us, const mt_sil_edge* e, uint32_t n) {
  uint32_t ran = 0, i = 0;
  while (1) {
    uint32_t until = (int32_t)(s->next_tick_us - t_us) <= 0 ? s->next_tick_us : t_us;
    for (; i < n && (int32_t)(e[i].t_us - until) <= 0; ++i) {
      uint8_t w = e[i].wheel & 1, p = gray_pos(e[i].ab), step = (uint8_t)((p - s->pos[w]) & 3);
      if (step == 1) s->count[w]++; else if (step == 3) s->count[w]--;
      s->pos[w] = p;
    }
    s->now_us = until;
    if (until != s->next_tick_us) break;
    tick(s); ran++; s->next_tick_us += 10000;
    if (until == t_us) break;
  }
  return ran;
}

void mt_sil_outputs(const mt_sil* s, float* l, float* r) { *l = s->duty[0]; *r = s->duty[1]; }
