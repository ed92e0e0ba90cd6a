// The C ABI over Firmware<SilHal>. mt_sil_advance walks from scheduler slot to
// scheduler slot (control at 100 Hz, telemetry), applying the edges that fall before
// each slot straight to the decoders, so its cost is O(edges + slots), not O(time).
#include "mitotiani_sil.h"
#include "mitotiani_sil_fleet.h"

#include <new>

#include "../../core/firmware.h"
#include "sil_hal.h"

using mitotiani::Firmware;
using mitotiani::kWheels;
using mitotiani::sil::SilHal;

struct mt_sil {
  explicit mt_sil(uint8_t id) : robot_id(id), firmware(), hal(firmware.hal()) { reset(); }
  void reset() {
    hal.reset();
    firmware.begin(robot_id, mitotiani::defaults::kBaud, boots++);  // nonces never repeat in this object
  }
  uint8_t robot_id;
  uint16_t boots = 0;
  Firmware<SilHal> firmware;
  SilHal& hal;
};

namespace {
inline bool after(uint32_t a, uint32_t b) { return static_cast<int32_t>(a - b) > 0; }

// Apply edges[*i..] with t <= limit; edges for a wheel that does not exist are skipped.
inline void apply_edges(mt_sil* s, const mt_sil_edge* edges, uint32_t n, uint32_t* i, uint32_t limit) {
  while (*i < n && !after(edges[*i].t_us, limit)) {
    const mt_sil_edge& e = edges[*i];
    if (e.wheel < kWheels) s->hal.decoders[e.wheel].update(static_cast<uint8_t>(e.ab & 3u), e.t_us);
    ++*i;
  }
}
}  // namespace

extern "C" {

uint32_t mt_sil_abi_version(void) { return MT_SIL_ABI_VERSION; }

mt_sil* mt_sil_create(uint8_t robot_id) { return new (std::nothrow) mt_sil(robot_id); }

mt_sil* mt_sil_create_with_key(uint8_t robot_id, const uint8_t key[16]) {
  mt_sil* s = mt_sil_create(robot_id);
  if (s && key) {
    for (uint8_t i = 0; i < 16; ++i) s->hal.key[i] = key[i];
  }
  return s;
}

void mt_sil_destroy(mt_sil* s) { delete s; }

void mt_sil_reset(mt_sil* s) {
  if (s) s->reset();
}

uint32_t mt_sil_advance(mt_sil* s, uint32_t t_us, const mt_sil_edge* edges, uint32_t n) {
  if (!s) return 0;
  if (!edges) n = 0;
  uint32_t ticks = 0, i = 0;
  s->firmware.poll();  // bytes written since the last call, at the current time
  for (;;) {
    const uint32_t slot = s->firmware.next_wakeup_us();
    // After a poll every slot lies in the future; the second test only guards the loop.
    if (after(slot, t_us) || !after(slot, s->hal.now_us)) break;
    apply_edges(s, edges, n, &i, slot);
    s->hal.now_us = slot;
    if (s->firmware.poll()) ++ticks;
  }
  apply_edges(s, edges, n, &i, t_us);
  if (after(t_us, s->hal.now_us)) {
    s->hal.now_us = t_us;
    s->firmware.poll();
  }
  return ticks;
}

void mt_sil_outputs(const mt_sil* s, float* duty_left, float* duty_right) {
  const float scale = 1.0f / mitotiani::kDutyFullScale;
  if (duty_left) *duty_left = s ? s->hal.duty[mitotiani::kLeft] * scale : 0.0f;
  if (duty_right) *duty_right = s ? s->hal.duty[mitotiani::kRight] * scale : 0.0f;
}

uint32_t mt_sil_uart_write(mt_sil* s, const uint8_t* data, uint32_t n) {
  if (!s || !data) return 0;
  uint32_t accepted = 0;
  while (accepted < n && s->hal.rx.push(data[accepted])) ++accepted;
  return accepted;
}

uint32_t mt_sil_uart_read(mt_sil* s, uint8_t* out, uint32_t cap) {
  if (!s || !out) return 0;
  uint32_t n = 0;
  while (n < cap && s->hal.tx.pop(out[n])) ++n;
  return n;
}

uint32_t mt_sil_run(const mt_sil_fleet* f, const mt_sil_edge* edges, const intptr_t* edge_starts,
                    uint32_t first, uint32_t count) {
  if (!f) return 0;
  uint32_t sent = 0;
  for (uint32_t i = first; i < first + count; ++i) {
    mt_sil* s = f->robots[i];
    f->tx_len[i] = 0;
    if (!s) continue;
    if (f->rx_len[i]) f->rx_len[i] = mt_sil_uart_write(s, f->rx[i], f->rx_len[i]);
    const intptr_t e0 = edges ? edge_starts[i] : 0, e1 = edges ? edge_starts[i + 1] : 0;
    f->ticks[i] += mt_sil_advance(s, f->t_us[i], edges ? edges + e0 : nullptr, static_cast<uint32_t>(e1 - e0));
    mt_sil_outputs(s, f->duty + 2 * i, f->duty + 2 * i + 1);
    sent += f->tx_len[i] = mt_sil_uart_read(s, f->tx + static_cast<uintptr_t>(f->tx_cap) * i, f->tx_cap);
  }
  return sent;
}

}  // extern "C"
