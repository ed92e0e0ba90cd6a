// Cycle counts of the control tick's pieces on the ATmega328P, for
// benchmarks/firmware_tick_cycles.py. Timer1 runs at clk/1 as a cycle counter with
// interrupts off; results go out on the UART as "name ticks mean max" lines, which
// simavr prints, then the MCU sleeps with interrupts off (simavr's end of run).
// Not part of the robot image.
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "../../../core/drive.h"
#include "../../../core/robot_defaults.h"
#include "../../../core/siphash.h"
#include "../board.h"
#include "../clock.h"
#include "../encoders.h"

using namespace mitotiani;

namespace {

void put(char c) {
  while (!(UCSR0A & _BV(UDRE0))) {
  }
  UDR0 = c;
}
void put_str(const char* s) {
  while (*s) put(*s++);
}
void put_u32(uint32_t v) {
  char buf[11];
  uint8_t n = 0;
  do {
    buf[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v);
  while (n) put(buf[--n]);
}

struct Stats {
  uint32_t sum = 0;
  uint16_t max = 0;
  uint16_t n = 0;
  void add(uint16_t c) {
    sum += c;
    if (c > max) max = c;
    ++n;
  }
  void print(const char* name) const {
    put_str(name);
    put(' ');
    put_u32(n);
    put(' ');
    put_u32(n ? sum / n : 0);
    put(' ');
    put_u32(max);
    put('\n');
  }
};

// Cycles of the timer read itself, subtracted from every measurement.
uint16_t g_overhead;

inline uint16_t start() {
  TCNT1 = 0;
  return 0;
}
inline uint16_t stop() {
  const uint16_t c = TCNT1;
  return static_cast<uint16_t>(c - g_overhead);
}

// Wheels at constant speeds (rad/s): the counts and edge times a tick would see.
struct FakeWheels {
  EncoderReading r[kWheels];
  float pos[kWheels];
  float rate[kWheels];  // counts per us
  void begin(float left, float right) {
    const float counts_per_rad = 1e9f / defaults::kMradUsPerCount;
    rate[kLeft] = left * counts_per_rad * 1e-6f;
    rate[kRight] = right * counts_per_rad * 1e-6f;
    for (uint8_t w = 0; w < kWheels; ++w) {
      r[w] = EncoderReading{0, 0, 0};
      pos[w] = 0.5f;
    }
  }
  void at(uint32_t t_us, uint32_t dt_us) {
    for (uint8_t w = 0; w < kWheels; ++w) {
      const float p0 = pos[w];
      pos[w] += rate[w] * dt_us;
      const int32_t c0 = static_cast<int32_t>(p0 < 0 ? p0 - 1 : p0);
      const int32_t c1 = static_cast<int32_t>(pos[w] < 0 ? pos[w] - 1 : pos[w]);
      if (c1 != c0) {
        r[w].count += c1 - c0;
        const float boundary = static_cast<float>(c1 > c0 ? c1 : c0);
        r[w].last_edge_us = t_us - dt_us + static_cast<uint32_t>((boundary - p0) / rate[w]);
      }
    }
  }
};

Drive g_drive;

void run(const char* name, float left, float right, bool drive) {
  FakeWheels wheels;
  wheels.begin(left, right);
  g_drive.begin(wheels.r);
  const DriveSettings s = {{defaults::kKp, defaults::kKi, defaults::kKd, defaults::kKff},
                           defaults::kOutputLimit, kDefaultMaxSpeedMradS,
                           kDefaultMaxAccelDeciRadS2, 60000};
  g_drive.configure(s);
  Stats stats;
  uint32_t t = 0;
  for (uint16_t k = 0; k < 300; ++k) {
    t += Drive::kPeriodUs;
    wheels.at(t, Drive::kPeriodUs);
    if (drive && k % 3 == 0) g_drive.command(static_cast<int16_t>(left * 1000), static_cast<int16_t>(right * 1000), t);
    start();
    g_drive.tick(wheels.r, t);
    const uint16_t c = stop();
    if (k >= 20) stats.add(c);  // after the ramp-up
  }
  stats.print(name);
}

PidTuning g_tuning;
VelocityPid g_pid;
SpeedEstimator g_est;
SetpointShaper g_shaper;

void pieces() {
  g_tuning.configure(PidGains{defaults::kKp, defaults::kKi, defaults::kKd, defaults::kKff}, 1.0f);
  g_pid.start(0, 0);
  Stats pid, est, shaper;
  volatile int16_t sink;
  for (int16_t k = 0; k < 100; ++k) {
    start();
    sink = g_pid.update(g_tuning, 5000, static_cast<int16_t>(4900 + k));
    pid.add(stop());
  }
  g_est.reset(0, 0);
  for (int16_t k = 1; k < 100; ++k) {
    start();
    sink = g_est.update(k * 8, static_cast<uint32_t>(k) * 10000 - 37, static_cast<uint32_t>(k) * 10000);
    est.add(stop());
  }
  g_shaper.configure(25000, 1200);
  g_shaper.start(0);
  g_shaper.set_target(20000);
  for (int16_t k = 0; k < 100; ++k) {
    start();
    sink = g_shaper.step();
    shaper.add(stop());
  }
  (void)sink;
  pid.print("pid_update");
  est.print("estimator_update");
  shaper.print("shaper_step");
}

// The encoder interrupts: drive an encoder pin as an output (INT0 and pin-change
// interrupts also fire on output changes) and time the toggle plus the handler. A
// channels interrupt on INT0/INT1 (one wheel), B channels on PCINT2 (both wheels
// looked at); in x4 decoding half the edges are of each channel.
Stats time_edges(uint8_t pin) {
  Stats isr;
  DDRD |= _BV(pin);
  for (uint8_t k = 0; k < 100; ++k) {
    sei();
    start();
    PIND = _BV(pin);  // writing PINx toggles the pin
    __asm__ __volatile__("nop\n\tnop\n\tnop");
    const uint16_t c = stop();
    cli();
    isr.add(c);
  }
  DDRD &= static_cast<uint8_t>(~_BV(pin));
  return isr;
}

void encoder_isr() {
  avr::clock_init();
  avr::encoders_init();
  Stats read;
  for (uint8_t k = 0; k < 50; ++k) {
    start();
    EncoderReading r[kWheels];
    avr::encoders_read(r);
    read.add(stop());
    (void)r;
  }
  read.print("encoders_read");
  const Stats a = time_edges(MT_ENC_LEFT_A);
  const Stats b = time_edges(MT_ENC_LEFT_B);
  a.print("encoder_isr_a_edge");
  b.print("encoder_isr_b_edge");
  Stats both;
  both.sum = a.sum + b.sum;
  both.n = a.n + b.n;
  both.max = a.max > b.max ? a.max : b.max;
  both.print("encoder_isr_per_edge");
}

// The MAC check of one setpoint: SipHash-2-4 under the session key over the 9 bytes
// counter, id and payload (core/frame_auth.h).
void mac() {
  static uint8_t key[kSipKeySize], msg[9];
  for (uint8_t i = 0; i < sizeof(key); ++i) key[i] = i;
  Stats st;
  static uint8_t tag[8];
  for (uint8_t k = 0; k < 20; ++k) {
    msg[0] = k;
    start();
    siphash24(key, msg, sizeof(msg), tag);
    st.add(stop());
  }
  st.print("mac_setpoint");
  // The 64 reference vectors (key 00..0f, messages 00 01 .. n-1) through the AVR code,
  // folded by XOR: "mac_reference_vectors 64 1 0" when the fold is the reference's.
  static uint8_t ref[64];
  for (uint8_t i = 0; i < 64; ++i) ref[i] = i;
  uint8_t fold[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (uint8_t n = 0; n < 64; ++n) {
    siphash24(key, ref, n, tag);
    for (uint8_t i = 0; i < 8; ++i) fold[i] ^= tag[i];
  }
  static const uint8_t kFold[8] = {0x5e, 0x11, 0x4e, 0x8c, 0xdb, 0x2f, 0x13, 0x45};  // 0x45132fdb8c4e115e
  bool ok = true;
  for (uint8_t i = 0; i < 8; ++i) ok = ok && fold[i] == kFold[i];
  put_str("mac_reference_vectors 64 ");
  put_u32(ok ? 1 : 0);
  put_str(" 0\n");
}

}  // namespace

int main() {
  cli();
  UBRR0 = 8;  // 115200 at 16 MHz; the emulator does not care
  UCSR0B = _BV(TXEN0);
  TCCR1A = 0;
  TCCR1B = _BV(CS10);  // clk/1: TCNT1 counts cycles
  start();
  g_overhead = TCNT1;
  run("tick_motors_off_still", 0.0f, 0.0f, false);
  run("tick_driving_0.3", 0.3f, -0.3f, true);
  run("tick_driving_5", 5.0f, 5.0f, true);
  run("tick_driving_20", 20.0f, -20.0f, true);
  pieces();
  encoder_isr();
  mac();
  put_str("done\n");
  while (!(UCSR0A & _BV(TXC0))) {
  }
  sleep_enable();
  sleep_cpu();
  for (;;) {
  }
}
