// GENERATED from mitotiani_v1.toml by `python -m mitotiani.firmware.defaults`; do not edit.
// The firmware's power-up configuration; the host may change most of it at run
// time with a config message. tests/firmware checks that this file is current.
#pragma once
#include <stdint.h>

namespace mitotiani {
namespace defaults {

constexpr float kPidRateHz = 100.0f;  // control (PID) rate
constexpr float kKp = 0.06f;  // duty per rad/s
constexpr float kKi = 0.9f;  // duty per rad
constexpr float kKd = 0.0f;  // duty per rad/s^2
constexpr float kKff = 0.034f;  // duty per rad/s of setpoint
constexpr float kOutputLimit = 1.0f;  // PWM duty limit
constexpr float kMaxWheelSpeedRadS = 25.0f;  // setpoint clamp
constexpr float kMaxWheelAccelRadS2 = 120.0f;  // setpoint slew limit
constexpr uint32_t kBaud = 38400UL;  // UART baud (HC-05 data mode)
constexpr uint16_t kWatchdogMs = 300;  // link silence -> motors off
constexpr uint8_t kTelemetryHz = 20;  // telemetry rate
constexpr uint16_t kCountsPerMotorRev = 12;  // x4 edges of both channels
constexpr float kGearRatio = 78.125f;  // motor revolutions per wheel revolution
constexpr uint32_t kMradUsPerCount = 6702064UL;  // 2*pi/937.5 rad per count, in mrad*us

}  // namespace defaults
}  // namespace mitotiani
