/* Processor in the loop: the AVR image that would be flashed, run by simavr at 16 MHz,
 * behind the same C ABI as the SIL library (docs/architecture.md) with prefix mt_pil_.
 *
 * Pins come from the firmware's board header: the Python build reads
 * firmware/targets/avr/board.h and passes them as -D flags (MT_ENC_*_PORT/_BIT,
 * MT_DIR_*_PORT/_BIT, MT_PWM_*_OCR = 'A' or 'B' of Timer1), so there is one pin map.
 *
 * Time: t_us counts µs since create/reset, 32-bit and wrapping as on the MCU; the
 * emulator runs t_us * 16 cycles. Nothing here sleeps to wall time.
 *
 * UART0: bytes given to mt_pil_uart_write wait in a wire queue and enter the MCU one at
 * a time, one frame time apart at the baud the firmware configured (UBRR0, U2X0,
 * UCSR0C), so its receive ring buffer sees the timing of a real line. What the
 * firmware transmits (paced by simavr's UDRE timing) is collected for mt_pil_uart_read.
 *
 * Tick probe (optional, for counting ticks and measuring their cycles): the control
 * tick runs from the entry of `start_pc` to the return of the next call of `end_pc`
 * (byte addresses from the ELF symbol table). The first start after a reset is the
 * firmware's begin(), not a tick, when skip_first is set.
 *
 * Interrupts: each vector entry is timed to its RETI, per vector (mt_pil_isr_stats_get).
 *
 * Battery: the board's divider (MT_BATTERY_*, -D flags from board.h as well) puts a
 * fraction of the pack voltage on the battery's ADC pin; AVcc, the firmware's reference,
 * is MT_BATTERY_VREF_MV. The pin is sampled when a conversion starts (on_adc_start()).
 *
 * Where simavr 1.6 differs from the datasheet, the fix sits next to its cause:
 * complete_timer1_modes(), attach() (strict level interrupts), drive_pin() (pull-ups),
 * on_adc_start() (sample and hold, 1024-step transfer function).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <avr_adc.h>
#include <avr_eeprom.h>
#include <avr_extint.h>
#include <avr_ioport.h>
#include <avr_timer.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_hex.h>
#include <sim_io.h>
#include <sim_irq.h>

#define MT_PIL_API __attribute__((visibility("default")))
#define MT_PIL_ABI_VERSION 1u

#define F_CPU_HZ 16000000u
#define CYCLES_PER_US (F_CPU_HZ / 1000000u)
#define WIRE_QUEUE 1024u
#define TX_BUFFER 4096u

/* ATmega328P data-space addresses (datasheet, register summary; SPL/SPH come from
 * sim_avr.h). */
enum {
  R_PORT_BASE = 0x25, /* PORTB; PORTC = 0x28, PORTD = 0x2B (PINx = -2, DDRx = -1) */
  R_TCCR1A = 0x80, R_TCCR1B = 0x81,
  R_ICR1L = 0x86, R_OCR1AL = 0x88, R_OCR1BL = 0x8A,
  R_UCSR0A = 0xC0, R_UCSR0B = 0xC1, R_UCSR0C = 0xC2, R_UBRR0L = 0xC4, R_UBRR0H = 0xC5,
};

#if !defined(MT_ENC_LEFT_A_PORT) || !defined(MT_ENC_RIGHT_B_BIT) || !defined(MT_PWM_LEFT_OCR) || \
    !defined(MT_DIR_RIGHT_BIT) || !defined(MT_BATTERY_ADC) || !defined(MT_BATTERY_R_TOP_OHM) || \
    !defined(MT_BATTERY_R_BOTTOM_OHM) || !defined(MT_BATTERY_VREF_MV)
#error "build through mitotiani_sim.pil.build: it passes the firmware's pin map and divider as -D flags"
#endif
#define ADC_TOP 1023u /* 10-bit converter */
#if MT_BATTERY_VREF_MV < ADC_TOP
#error "on_adc_start() needs a reference of at least 1023 mV (one millivolt below one ADC step)"
#endif

typedef struct {
  uint32_t t_us;
  uint8_t wheel;
  uint8_t ab;
  uint8_t pad[2];
} mt_pil_edge;

typedef struct {
  uint32_t ticks;        /* completed ticks since create */
  uint32_t last_cycles;  /* cycles of the last tick, interrupts included */
  uint32_t max_cycles;
  uint64_t sum_cycles;
} mt_pil_tick_stats;

#define N_VECTORS 26 /* ATmega328P: 26 vectors of 4 bytes (JMP) from address 0 */

typedef struct {
  uint32_t count;       /* entries since create */
  uint64_t cycles;      /* from the vector to the return of its RETI */
} mt_pil_isr_stats;

typedef struct mt_pil {
  avr_t* avr;
  uint8_t robot_id;
  uint64_t base_cycle; /* avr->cycle at t_us = 0 */
  uint64_t t_us;       /* unwrapped time of the last advance */
  avr_irq_t* enc_irq[2][2]; /* [wheel][A, B] */
  char enc_port[2][2];
  uint8_t enc_bit[2][2];
  uint8_t enc_ab[2];
  uint8_t ext_mask[3], ext_value[3]; /* externally driven pins of ports B, C, D */
  avr_irq_t* uart_in;
  uint8_t wire[WIRE_QUEUE];
  uint32_t wire_head, wire_len;
  uint64_t next_rx_cycle;
  uint8_t tx[TX_BUFFER];
  uint32_t tx_len;
  uint32_t tx_dropped;
  /* tick probe */
  uint32_t probe_start, probe_end;
  int probe_skip_first, probe_seen_start;
  int tick_open, ret_armed;
  uint32_t ret_pc;
  uint16_t ret_sp;
  uint64_t tick_start_cycle;
  mt_pil_tick_stats stats;
  /* interrupt accounting */
  int isr_vector; /* vector being serviced, -1 when none */
  uint32_t isr_ret_pc;
  uint16_t isr_ret_sp;
  uint64_t isr_start_cycle;
  mt_pil_isr_stats isr[N_VECTORS];
  uint64_t isr_cycles_in_ticks;
  /* battery: pack voltage (written by the host thread, read when a conversion starts) */
  uint32_t battery_mv;
  avr_irq_t* battery_irq;
} mt_pil;

static void no_sleep(avr_t* avr, avr_cycle_count_t how_long) {
  (void)avr;
  (void)how_long; /* the caller adds the slept cycles; never wait for the wall clock */
}

static void on_uart_output(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  mt_pil* p = (mt_pil*)param;
  if (p->tx_len < TX_BUFFER) p->tx[p->tx_len++] = (uint8_t)value;
  else p->tx_dropped++;
}

static void quiet_logger(avr_t* avr, const int level, const char* format, va_list ap) {
  /* simavr reports crashes and bad opcodes at LOG_ERROR; keep those, drop chatter. */
  if (level > LOG_ERROR) return;
  (void)avr;
  vfprintf(stderr, format, ap);
}

static uint8_t port_reg(char port) { return (uint8_t)(R_PORT_BASE + 3 * (port - 'B')); }
static int pin_level(const avr_t* avr, char port, int bit) {
  return (avr->data[port_reg(port)] >> bit) & 1;
}
static int pin_is_output(const avr_t* avr, char port, int bit) {
  return (avr->data[port_reg(port) - 1] >> bit) & 1;
}
static uint16_t reg16(const avr_t* avr, uint16_t low) {
  return (uint16_t)(avr->data[low] | (avr->data[low + 1] << 8));
}

/* Bus cycles of one UART frame (start + data + parity + stop bits) at the firmware's
 * configured divisor. */
static uint64_t uart_frame_cycles(const avr_t* avr) {
  const uint8_t a = avr->data[R_UCSR0A], b = avr->data[R_UCSR0B], c = avr->data[R_UCSR0C];
  const uint32_t ubrr = (uint32_t)(avr->data[R_UBRR0L] | ((avr->data[R_UBRR0H] & 0x0F) << 8));
  const uint32_t divisor = ((a & 0x02) ? 8u : 16u) * (ubrr + 1u);
  const uint32_t size = ((c >> 1) & 3u) | ((b & 0x04) ? 4u : 0u);
  const uint32_t data_bits = size >= 7 ? 9 : 5 + (size & 3u);
  const uint32_t parity = (c & 0x20) ? 1 : 0;
  const uint32_t stop = (c & 0x08) ? 2 : 1;
  return (uint64_t)divisor * (1 + data_bits + parity + stop);
}

/* simavr 1.6 lists no Timer1 waveform modes 10 and 11 (phase-correct PWM with TOP =
 * ICR1 or OCR1A), which the firmware uses. In a mode it does not know, simavr also keeps
 * the input capture on ICP1 = PB0 armed, so each change of the right motor's direction
 * pin (PB0) copied TCNT1 into ICR1 and wiped out the PWM TOP. The datasheet disables
 * input capture whenever ICR1 is TOP. Modes 8 and 9 (phase and frequency correct) are in
 * the table with that rule; 10 and 11 differ from them only in when OCR1x updates. */
static void complete_timer1_modes(avr_t* avr) {
  for (avr_io_t* io = avr->io_port; io; io = io->next) {
    if (strcmp(io->kind, "timer") != 0) continue;
    avr_timer_t* t = (avr_timer_t*)io;
    if (t->name != '1') continue;
    if (t->wgm_op[10].kind == avr_timer_wgm_none) t->wgm_op[10] = t->wgm_op[8];
    if (t->wgm_op[11].kind == avr_timer_wgm_none) t->wgm_op[11] = t->wgm_op[9];
  }
}

static void attach(mt_pil* p) {
  avr_t* avr = p->avr;
  avr->sleep = no_sleep;
  /* The board's 5 V rail feeds VCC and AVcc; AREF is only a capacitor on a Nano, so
   * it stays 0 (simavr warns if the firmware ever selects it). */
  avr->vcc = avr->avcc = MT_BATTERY_VREF_MV;
  /* No conversion has run since power-up: the ADC data register reads 0, as on the MCU
   * (simavr computes ADCL at read time from the last value raised on the pin). */
  avr_raise_irq(p->battery_irq, 0);
  /* simavr's "strict" low-level INT0/INT1 starts a poll on every cycle when a pin goes
   * low in the reset mode (ISC = 00, level) and keeps polling while it stays low, even
   * after the firmware selects "any change": a 5x slower emulation with encoders
   * sitting at A = B = 0, and no interrupt more or less (checked by counting vectors).
   * The firmware uses no level-triggered interrupt. */
  avr_extint_set_strict_lvl_trig(avr, 0, 0);
  avr_extint_set_strict_lvl_trig(avr, 1, 0);
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
  flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  /* Robot id in EEPROM byte 0, where the firmware reads it (as avrdude would write it). */
  uint8_t id = p->robot_id;
  avr_eeprom_desc_t ee = {.ee = &id, .offset = 0, .size = 1};
  avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &ee);
}

/* A conversion starts (simavr raises ADC_IRQ_OUT_TRIGGER when ADSC is set): put the
 * battery's divided voltage on its pin now. Two simavr 1.6 gaps are closed here:
 * - it computes ADCL when ADCL is read, from the pin's value at that moment; the MCU
 *   holds the value sampled at the start of the conversion (datasheet: 1.5 ADC clocks
 *   in), which is what the firmware's "one conversion late" reading relies on;
 * - it scales by 1023/Vref where the datasheet has ADC = Vin * 1024 / Vref: so the
 *   harness converts itself (truncating, saturating at 0x3FF) and raises the smallest
 *   millivolt value that simavr's formula maps to that code. */
static uint32_t battery_code(uint32_t battery_mv) {
  const uint64_t code = (uint64_t)battery_mv * MT_BATTERY_R_BOTTOM_OHM * (ADC_TOP + 1u) /
                        ((uint64_t)(MT_BATTERY_R_TOP_OHM + MT_BATTERY_R_BOTTOM_OHM) * MT_BATTERY_VREF_MV);
  return code > ADC_TOP ? ADC_TOP : (uint32_t)code;
}

static void on_adc_start(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  (void)value; /* the mux: the battery pin carries its voltage whichever channel is read */
  mt_pil* p = (mt_pil*)param;
  const uint32_t code = battery_code(__atomic_load_n(&p->battery_mv, __ATOMIC_RELAXED));
  const uint32_t pin_mv = (code * MT_BATTERY_VREF_MV + ADC_TOP - 1u) / ADC_TOP; /* ceil */
  avr_raise_irq(p->battery_irq, pin_mv);
}

/* The encoder drives the pin: declared to simavr as an external level, or the
 * firmware's pull-up (PORTx = 1 on an input) would override it at the next PORTx write;
 * then raised, which sets PINx and fires INTn/PCINTn as a real edge does. */
static void drive_pin(mt_pil* p, int wheel, int ch, int level) {
  const int port = p->enc_port[wheel][ch] - 'B';
  const uint8_t bit = (uint8_t)(1u << p->enc_bit[wheel][ch]);
  p->ext_mask[port] |= bit;
  p->ext_value[port] = (uint8_t)(level ? (p->ext_value[port] | bit) : (p->ext_value[port] & ~bit));
  avr_ioport_external_t ext = {.name = (unsigned long)p->enc_port[wheel][ch] & 0x7F,
                               .mask = p->ext_mask[port], .value = p->ext_value[port]};
  avr_ioctl(p->avr, AVR_IOCTL_IOPORT_SET_EXTERNAL(p->enc_port[wheel][ch]), &ext);
  avr_raise_irq(p->enc_irq[wheel][ch], (uint32_t)level);
}

/* At power-up, and after a reset (which clears the PINx registers), the pins carry the
 * encoders' present levels: a reset does not move the wheels. */
static void drive_encoder_pins(mt_pil* p) {
  for (int w = 0; w < 2; ++w) {
    for (int ch = 0; ch < 2; ++ch) {
      const int level = (p->enc_ab[w] >> ch) & 1;
      drive_pin(p, w, ch, level);
      /* A reset zeroed PINx, and simavr does not notify a raise to the level the pin
       * already had: write the level into PINx as the input synchroniser would. */
      uint8_t* pin = &p->avr->data[port_reg(p->enc_port[w][ch]) - 2];
      const uint8_t bit = (uint8_t)(1u << p->enc_bit[w][ch]);
      *pin = (uint8_t)(level ? (*pin | bit) : (*pin & ~bit));
    }
  }
}

static void clear_state(mt_pil* p) {
  p->base_cycle = p->avr->cycle;
  p->t_us = 0;
  p->wire_head = p->wire_len = 0;
  p->next_rx_cycle = 0;
  p->tx_len = 0;
  p->probe_seen_start = 0;
  p->tick_open = p->ret_armed = 0;
  p->isr_vector = -1;
}

MT_PIL_API uint32_t mt_pil_abi_version(void) { return MT_PIL_ABI_VERSION; }

MT_PIL_API mt_pil* mt_pil_create(const char* elf_path, uint8_t robot_id) {
  static int logger_set = 0;
  if (!logger_set) {
    avr_global_logger_set(quiet_logger);
    logger_set = 1;
  }
  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  if (!elf_path || elf_read_firmware(elf_path, &fw) != 0) return NULL;
  avr_t* avr = avr_make_mcu_by_name("atmega328p");
  if (!avr) return NULL;
  if (avr_init(avr) != 0) {
    free(avr);
    return NULL;
  }
  fw.frequency = F_CPU_HZ;
  avr_load_firmware(avr, &fw);
  avr->frequency = F_CPU_HZ;
  avr->log = LOG_ERROR;
  complete_timer1_modes(avr);
  free(fw.flash);
  free(fw.eeprom);

  mt_pil* p = (mt_pil*)calloc(1, sizeof *p);
  if (!p) {
    avr_terminate(avr);
    return NULL;
  }
  p->avr = avr;
  p->robot_id = robot_id;
  const char ports[2][2] = {{MT_ENC_LEFT_A_PORT, MT_ENC_LEFT_B_PORT}, {MT_ENC_RIGHT_A_PORT, MT_ENC_RIGHT_B_PORT}};
  const uint8_t bits[2][2] = {{MT_ENC_LEFT_A_BIT, MT_ENC_LEFT_B_BIT}, {MT_ENC_RIGHT_A_BIT, MT_ENC_RIGHT_B_BIT}};
  for (int w = 0; w < 2; ++w) {
    for (int ch = 0; ch < 2; ++ch) {
      p->enc_port[w][ch] = ports[w][ch];
      p->enc_bit[w][ch] = bits[w][ch];
      p->enc_irq[w][ch] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(ports[w][ch]), bits[w][ch]);
    }
  }
  p->battery_irq = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + MT_BATTERY_ADC);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_OUT_TRIGGER), on_adc_start, p);
  p->uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          on_uart_output, p);
  attach(p);
  drive_encoder_pins(p); /* both encoders at A = B = 0, as the plant starts */
  clear_state(p);
  return p;
}

/* The robot's MAC key in EEPROM bytes 16..31 (firmware/targets/avr/eeprom.h), where
 * `mitotiani flash` writes it; mt_pil_create leaves the image's own (the test key). */
MT_PIL_API mt_pil* mt_pil_create_with_key(const char* elf_path, uint8_t robot_id, const uint8_t key[16]) {
  mt_pil* p = mt_pil_create(elf_path, robot_id);
  if (p && key) {
    avr_eeprom_desc_t ee = {.ee = (uint8_t*)key, .offset = 16, .size = 16};
    avr_ioctl(p->avr, AVR_IOCTL_EEPROM_SET, &ee);
  }
  return p;
}

/* An Intel HEX of EEPROM bytes (what `mitotiani flash` hands to avrdude -U eeprom), read by
 * simavr's own parser and written where it says, before the MCU starts. Its robot id byte,
 * if it has one, is kept over resets as avrdude's would be. Bytes written, or -1. */
MT_PIL_API int mt_pil_load_eeprom_hex(mt_pil* p, const char* path) {
  if (!p || !path) return -1;
  ihex_chunk_p chunks = NULL;
  const int n = read_ihex_chunks(path, &chunks);
  if (n < 0) return -1;
  int written = 0;
  for (int i = 0; i < n && written >= 0; ++i) {
    if (chunks[i].baseaddr + chunks[i].size > 1024u) {
      written = -1; /* past the ATmega328P's 1 KiB of EEPROM */
      break;
    }
    avr_eeprom_desc_t ee = {.ee = chunks[i].data, .offset = (uint16_t)chunks[i].baseaddr,
                            .size = (uint16_t)chunks[i].size};
    avr_ioctl(p->avr, AVR_IOCTL_EEPROM_SET, &ee);
    if (chunks[i].baseaddr == 0 && chunks[i].size > 0) p->robot_id = chunks[i].data[0];
    written += (int)chunks[i].size;
  }
  free_ihex_chunks(chunks);
  return written;
}

MT_PIL_API void mt_pil_destroy(mt_pil* p) {
  if (!p) return;
  avr_terminate(p->avr);
  free(p->avr);
  free(p);
}

MT_PIL_API void mt_pil_reset(mt_pil* p) {
  avr_reset(p->avr);
  attach(p); /* the UART's reset restores its default flags */
  drive_encoder_pins(p);
  clear_state(p);
}

/* ---- the run loop ------------------------------------------------------------------ */

static void probe(mt_pil* p) {
  avr_t* avr = p->avr;
  const uint32_t pc = avr->pc;
  if (p->ret_armed) {
    const uint16_t sp = reg16(avr, R_SPL);
    if (pc == p->ret_pc && sp == p->ret_sp) {
      const uint64_t cycles = avr->cycle - p->tick_start_cycle;
      p->stats.ticks++;
      p->stats.last_cycles = (uint32_t)cycles;
      if (cycles > p->stats.max_cycles) p->stats.max_cycles = (uint32_t)cycles;
      p->stats.sum_cycles += cycles;
      p->ret_armed = p->tick_open = 0;
    }
    return;
  }
  if (pc == p->probe_start) {
    const int is_begin = p->probe_skip_first && !p->probe_seen_start;
    p->probe_seen_start = 1;
    if (!is_begin) {
      p->tick_open = 1;
      p->tick_start_cycle = avr->cycle;
    }
  }
  if (p->tick_open && pc == p->probe_end) {
    /* Just after CALL: SP points below the 2-byte return (word) address. */
    const uint16_t sp = reg16(avr, R_SPL);
    p->ret_pc = (uint32_t)((avr->data[sp + 1] << 8) | avr->data[sp + 2]) << 1;
    p->ret_sp = (uint16_t)(sp + 2);
    p->ret_armed = 1;
  }
}

/* Interrupt time: the core only reaches a vector address (other than reset) by taking
 * that interrupt; it is over when the RETI lands back on the pushed return address with
 * the stack as before. The firmware's ISRs do not re-enable interrupts, so one level. */
static void core_restarted(mt_pil* p);

static void account_isr(mt_pil* p) {
  avr_t* avr = p->avr;
  const uint32_t pc = avr->pc;
  if (pc == 0) {
    core_restarted(p); /* power-up, or simavr's own reset (hardware watchdog) */
    return;
  }
  if (p->isr_vector >= 0) {
    if (pc == p->isr_ret_pc && reg16(avr, R_SPL) == p->isr_ret_sp) {
      const uint64_t cycles = avr->cycle - p->isr_start_cycle;
      p->isr[p->isr_vector].cycles += cycles;
      if (p->tick_open) p->isr_cycles_in_ticks += cycles;
      p->isr_vector = -1;
    }
    return;
  }
  if (pc == 0 || pc >= 4 * N_VECTORS || (pc & 3)) return;
  const uint16_t sp = reg16(avr, R_SPL);
  p->isr_vector = (int)(pc >> 2);
  p->isr_ret_pc = (uint32_t)((avr->data[sp + 1] << 8) | avr->data[sp + 2]) << 1;
  p->isr_ret_sp = (uint16_t)(sp + 2);
  p->isr_start_cycle = avr->cycle;
  p->isr[p->isr_vector].count++;
}

/* The core is at its reset vector: after a hardware-watchdog reset simavr has cleared the
 * I/O registers and restored the UART's default flags, so set up the MCU's surroundings
 * again, as the board around a real MCU stays. Time is not restarted: the host's clock
 * (t_us) runs on; the firmware's own clock restarts, as on the MCU. */
static void core_restarted(mt_pil* p) {
  attach(p);
  drive_encoder_pins(p);
  p->probe_seen_start = 0;
  p->tick_open = p->ret_armed = 0;
  p->isr_vector = -1;
}

/* Runs to `stop` (absolute cycle), feeding the wire queue into the UART on time.
 * Returns 0, or -1 when the core stopped (crash or sleep with interrupts off). */
static int run_until(mt_pil* p, uint64_t stop) {
  avr_t* avr = p->avr;
  const int probing = p->probe_start != 0;
  while (avr->cycle < stop) {
    if (p->wire_len && avr->cycle >= p->next_rx_cycle) {
      const uint8_t byte = p->wire[p->wire_head];
      p->wire_head = (p->wire_head + 1) % WIRE_QUEUE;
      p->wire_len--;
      avr_raise_irq(p->uart_in, byte);
      p->next_rx_cycle = avr->cycle + uart_frame_cycles(avr);
    }
    uint64_t limit = stop;
    if (p->wire_len && p->next_rx_cycle < limit) limit = p->next_rx_cycle;
    while (avr->cycle < limit) {
      account_isr(p);
      if (probing) probe(p);
      const int state = avr_run(avr);
      if (state == cpu_Done || state == cpu_Crashed) return -1;
    }
  }
  return 0;
}

static uint64_t unwrap(uint64_t ref, uint32_t t) { return ref + (uint32_t)(t - (uint32_t)ref); }

MT_PIL_API uint32_t mt_pil_advance(mt_pil* p, uint32_t t_us, const mt_pil_edge* edges, uint32_t n) {
  const uint32_t ticks0 = p->stats.ticks;
  const uint64_t target = unwrap(p->t_us, t_us);
  for (uint32_t i = 0; i < n; ++i) {
    const mt_pil_edge* e = &edges[i];
    uint64_t t = unwrap(p->t_us, e->t_us);
    if (t > target) break; /* later edges are ignored, as in the SIL */
    if (e->wheel > 1) continue;
    if (run_until(p, p->base_cycle + t * CYCLES_PER_US) != 0) return p->stats.ticks - ticks0;
    const uint8_t old = p->enc_ab[e->wheel], ab = e->ab & 3u;
    p->enc_ab[e->wheel] = ab;
    if ((old ^ ab) & 1u) drive_pin(p, e->wheel, 0, ab & 1u);
    if ((old ^ ab) & 2u) drive_pin(p, e->wheel, 1, (ab >> 1) & 1u);
  }
  run_until(p, p->base_cycle + target * CYCLES_PER_US);
  p->t_us = target;
  return p->stats.ticks - ticks0;
}

/* ---- what the H-bridge and the host see ------------------------------------------ */

/* Timer1's TOP for its waveform mode (WGM13:0), or 0 when it is not a PWM mode. */
static uint16_t timer1_top(const avr_t* avr) {
  const uint8_t wgm = (uint8_t)((avr->data[R_TCCR1A] & 3u) | ((avr->data[R_TCCR1B] >> 1) & 0x0Cu));
  switch (wgm) {
    case 1: case 5: return 0x00FF;
    case 2: case 6: return 0x01FF;
    case 3: case 7: return 0x03FF;
    case 8: case 10: case 14: return reg16(avr, R_ICR1L);
    case 9: case 11: case 15: return reg16(avr, R_OCR1AL);
    default: return 0;
  }
}

static float wheel_duty(const avr_t* avr, char ocr, char dir_port, int dir_bit) {
  const int a = ocr == 'A';
  const char pwm_port = 'B';
  const int pwm_bit = a ? 1 : 2; /* OC1A = PB1, OC1B = PB2 */
  float duty = 0.0f;
  if (pin_is_output(avr, pwm_port, pwm_bit)) {
    const uint8_t com = (uint8_t)((avr->data[R_TCCR1A] >> (a ? 6 : 4)) & 3u);
    const uint16_t top = timer1_top(avr);
    if (com == 0 || top == 0) {
      duty = (float)pin_level(avr, pwm_port, pwm_bit); /* a plain output pin */
    } else {
      const uint16_t cmp = reg16(avr, a ? R_OCR1AL : R_OCR1BL);
      duty = cmp >= top ? 1.0f : (float)cmp / (float)top;
      if (com == 3) duty = 1.0f - duty; /* inverting mode */
    }
  }
  if (pin_is_output(avr, dir_port, dir_bit) && pin_level(avr, dir_port, dir_bit)) duty = -duty;
  return duty;
}

MT_PIL_API void mt_pil_outputs(const mt_pil* p, float* duty_left, float* duty_right) {
  *duty_left = wheel_duty(p->avr, MT_PWM_LEFT_OCR, MT_DIR_LEFT_PORT, MT_DIR_LEFT_BIT);
  *duty_right = wheel_duty(p->avr, MT_PWM_RIGHT_OCR, MT_DIR_RIGHT_PORT, MT_DIR_RIGHT_BIT);
}

MT_PIL_API uint32_t mt_pil_uart_write(mt_pil* p, const uint8_t* data, uint32_t n) {
  uint32_t accepted = 0;
  if (p->wire_len == 0 && p->next_rx_cycle < p->avr->cycle) p->next_rx_cycle = p->avr->cycle;
  while (accepted < n && p->wire_len < WIRE_QUEUE) {
    p->wire[(p->wire_head + p->wire_len) % WIRE_QUEUE] = data[accepted++];
    p->wire_len++;
  }
  return accepted;
}

MT_PIL_API uint32_t mt_pil_uart_read(mt_pil* p, uint8_t* out, uint32_t cap) {
  const uint32_t n = p->tx_len < cap ? p->tx_len : cap;
  memcpy(out, p->tx, n);
  memmove(p->tx, p->tx + n, p->tx_len - n);
  p->tx_len -= n;
  return n;
}

/* ---- extras beyond the SIL ABI: probes and diagnostics ----------------------------- */

MT_PIL_API void mt_pil_set_tick_probe(mt_pil* p, uint32_t start_pc, uint32_t end_pc, int skip_first) {
  p->probe_start = start_pc;
  p->probe_end = end_pc;
  p->probe_skip_first = skip_first;
  p->probe_seen_start = 1; /* begin() already ran if the core is past its start-up */
  if (p->avr->cycle == p->base_cycle) p->probe_seen_start = 0;
  p->tick_open = p->ret_armed = 0;
}

MT_PIL_API void mt_pil_tick_stats_get(const mt_pil* p, mt_pil_tick_stats* out) { *out = p->stats; }

/* Per-vector interrupt counts and cycles since create (out: N_VECTORS entries); returns
 * the interrupt cycles that fell inside control ticks (already in the tick figures). */
MT_PIL_API uint64_t mt_pil_isr_stats_get(const mt_pil* p, mt_pil_isr_stats* out, uint32_t n) {
  for (uint32_t i = 0; i < n && i < N_VECTORS; ++i) out[i] = p->isr[i];
  return p->isr_cycles_in_ticks;
}

/* Core state (simavr cpu_* value), program counter (bytes) and cycles since reset. */
MT_PIL_API int mt_pil_core_state(const mt_pil* p, uint32_t* pc, uint64_t* cycles) {
  *pc = p->avr->pc;
  *cycles = p->avr->cycle - p->base_cycle;
  return p->avr->state;
}

/* One byte of data space (RAM or I/O), for tests that look inside the MCU. */
MT_PIL_API uint8_t mt_pil_peek(const mt_pil* p, uint16_t addr) {
  return addr <= p->avr->ramend ? p->avr->data[addr] : 0;
}

/* The battery pack's voltage (mV) before the board's divider; the MCU sees it at the
 * next conversion it starts. It survives resets: the pack stays connected. */
MT_PIL_API void mt_pil_set_battery_mv(mt_pil* p, uint32_t battery_mv) {
  __atomic_store_n(&p->battery_mv, battery_mv, __ATOMIC_RELAXED);
}

MT_PIL_API uint32_t mt_pil_tx_dropped(const mt_pil* p) { return p->tx_dropped; }
