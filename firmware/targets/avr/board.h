// Pin map of the reference robot on an Arduino Nano (ATmega328P, 16 MHz). The wiring
// table in firmware/README.md is this file in words; change both together.
#pragma once
#include <avr/io.h>

// Encoders. A channels on the external interrupts, B channels on pin-change interrupts
// of port D, so every edge of both channels interrupts (x4 decoding).
#define MT_ENC_LEFT_A   PD2  // D2, INT0
#define MT_ENC_RIGHT_A  PD3  // D3, INT1
#define MT_ENC_LEFT_B   PD4  // D4, PCINT20
#define MT_ENC_RIGHT_B  PD5  // D5, PCINT21

// H-bridge (PWM + direction per motor, e.g. DRV8838/MAX14870 class drivers).
#define MT_PWM_LEFT     PB1  // D9,  OC1A
#define MT_PWM_RIGHT    PB2  // D10, OC1B
#define MT_DIR_LEFT     PD7  // D7
#define MT_DIR_RIGHT    PB0  // D8

// Battery (2S Li-ion/LiPo, up to 8.4 V): pack + -- 10k -- A7 -- 4.7k -- GND, read against
// AVcc (the Nano's 5 V). 8.4 V gives 2.69 V at A7; 1 count is ~15.3 mV at the pack.
#define MT_BATTERY_ADC          7      // A7 = ADC7 (analog only)
#define MT_BATTERY_R_TOP_OHM    10000UL
#define MT_BATTERY_R_BOTTOM_OHM 4700UL
#define MT_BATTERY_VREF_MV      5000UL // AVcc; the reading is as accurate as the regulator

// HC-05 on the hardware UART: D0 = RXD (from HC-05 TX), D1 = TXD (to HC-05 RX through
// a 1k/2k divider: the HC-05 RX pin is 3.3 V).
