// The robot firmware: everything one robot runs, as one object over a HAL. No globals,
// so the SIL library holds as many robots per process as the simulator wants.
//
// Main loop (poll(), called as often as possible on the MCU; by the SIL at each slot):
//   1. the control tick when due (100 Hz): encoders -> speed -> setpoint -> PID -> PWM;
//   2. up to Hal::kBytesPerPoll received bytes -> frames -> dispatch (bounded, so
//      garbage on the UART cannot starve the control tick);
//   3. telemetry when due.
// Safety rules: motors stay off until a hello with this firmware's schema fingerprint
// AND a valid setpoint with a valid MAC (frame_auth.h); link silence (watchdog_ms) or a stop turns them off; a reset
// starts over from "no handshake".
#pragma once
#include <stdint.h>

#include "hot_path.h"
#include "../generated/mitotiani_protocol.h"
#include "../hal/hal.h"
#include "command_link.h"
#include "config_check.h"
#include "drive.h"
#include "f32_fixed.h"
#include "frame_auth.h"
#include "periodic_task.h"
#include "robot_defaults.h"
#include "version.h"

namespace mitotiani {

// Counters that are not in the telemetry message (for tests and debugging).
struct LinkStats {
  uint16_t motion_refused;  // setpoints before a valid handshake
  uint16_t bad_setpoints;   // setpoints outside the schema range
  uint16_t unexpected;      // valid frames of robot-to-host messages
};

// The object owns its HAL (empty on the MCU, the simulated hardware in the SIL). It has
// no constructor work: on the MCU it lives in .bss and begin() sets every field.
template <class Hal>
class Firmware {
 public:
  Hal& hal() { return hal_; }
  const Hal& hal() const { return hal_; }

  // Power-up state: default configuration, no handshake, motors off. baud is the UART
  // rate, used to refuse telemetry rates the link cannot carry; boot numbers the resets
  // (the high half of every session nonce, so no nonce repeats across resets).
  void begin(uint8_t robot_id, uint32_t baud = defaults::kBaud, uint16_t boot = 0) {
    robot_id_ = robot_id;
    baud_ = baud;
    boot_ = boot;
    hellos_ = 0;
    auth_.reset();
    const uint32_t now = hal_.micros();
    config_.kp = f32_bits(defaults::kKp);
    config_.ki = f32_bits(defaults::kKi);
    config_.kd = f32_bits(defaults::kKd);
    config_.kff = f32_bits(defaults::kKff);
    config_.max_wheel_speed = static_cast<uint16_t>(kDefaultMaxSpeedMradS);
    config_.max_wheel_accel = kDefaultMaxAccelDeciRadS2;
    config_.watchdog_ms = defaults::kWatchdogMs;
    config_.telemetry_hz = defaults::kTelemetryHz;
    read_encoders();
    drive_.begin(readings_);
    link_.reset();
    handshake_done_ = false;
    identity_due_ = false;
    last_setpoint_seq_ = 0;
    stats_ = LinkStats{0, 0, 0};
    uptime_ms_ = 0;
    uptime_mark_us_ = now;
    control_.start(now, Drive::kPeriodUs);
    apply(config_, now);
    set_outputs();
  }

  // One pass of the main loop; returns true when a control tick ran.
  bool poll() {
    const uint32_t now = hal_.micros();
    while (now - uptime_mark_us_ >= 1000u) {
      uptime_mark_us_ += 1000u;
      ++uptime_ms_;
    }
    const bool ticked = control_.due(now);
    if (ticked) control_tick(now);
    uint8_t byte;
    for (uint16_t i = 0; i < Hal::kBytesPerPoll && hal_.read_byte(byte); ++i) {
      const proto::Frame* frame = link_.feed(byte);
      if (frame) dispatch(*frame, now);
    }
    // identity (21 B) and a telemetry frame (48 B) do not fit the AVR's 63-byte ring
    // together: the identity waits for room instead of being dropped.
    if (identity_due_ && hal_.write_space() >= proto::Identity::kPayloadSize + 7u) send_identity();
    if (telemetry_.due(now)) send_telemetry();
    return ticked;
  }

  // The next time poll() has scheduled work (the SIL steps straight to it).
  uint32_t next_wakeup_us() const {
    const uint32_t c = control_.next_us();
    if (!telemetry_.enabled()) return c;
    const uint32_t t = telemetry_.next_us();
    return static_cast<int32_t>(t - c) < 0 ? t : c;
  }

  uint16_t status() const {
    namespace st = proto::status;
    uint16_t s = 0;
    if (handshake_done_) s |= st::kHandshakeDone;
    if (drive_.enabled()) s |= st::kMotorsEnabled;
    if (drive_.watchdog_stopped()) s |= st::kWatchdogStop;
    if (readings_[kLeft].errors) s |= st::kEncoderFaultLeft;
    if (readings_[kRight].errors) s |= st::kEncoderFaultRight;
    if (drive_.saturated(kLeft)) s |= st::kSaturatedLeft;
    if (drive_.saturated(kRight)) s |= st::kSaturatedRight;
    if (hal_.reset_by_watchdog()) s |= st::kResetByWatchdog;
    if (hal_.rx_overflowed()) s |= st::kRxOverflow;
    if (auth_.in_backoff()) s |= st::kAuthBackoff;
    return s;
  }

  const proto::raw::Config& config() const { return config_; }
  const Drive& drive() const { return drive_; }
  const CommandLink& link() const { return link_; }
  const LinkStats& stats() const { return stats_; }
  const FrameAuth& auth() const { return auth_; }
  uint16_t loop_overruns() const { return control_.overruns(); }
  bool handshake_done() const { return handshake_done_; }

 private:
  // A function of its own (like set_outputs): the PIL harness times the control tick from
  // its entry to set_outputs()'s return.
  MT_NOINLINE void read_encoders() {
    hal_.encoders(readings_);
  }

  void control_tick(uint32_t now) {
    read_encoders();
    drive_.tick(readings_, now);
    set_outputs();
  }

  void set_outputs() {
    hal_.set_duty(kLeft, drive_.duty(kLeft));
    hal_.set_duty(kRight, drive_.duty(kRight));
  }

  void apply(const proto::raw::Config& c, uint32_t now) {
    config_ = c;
    const PidGains gains = {f32_from_bits(c.kp), f32_from_bits(c.ki), f32_from_bits(c.kd),
                            f32_from_bits(c.kff)};
    const DriveSettings s = {gains, defaults::kOutputLimit, static_cast<int16_t>(c.max_wheel_speed),
                             c.max_wheel_accel, c.watchdog_ms};
    drive_.configure(s);
    telemetry_.start(now, c.telemetry_hz ? 1000000UL / c.telemetry_hz : 0);
  }

  // The MAC verdict on a frame (kOk for messages without one). A setpoint before the
  // handshake is refused below without a MAC check, as before authentication existed.
  FrameAuth::Verdict authenticate(const proto::Frame& f) {
    if (!proto::Schema::authenticated(f.id)) return FrameAuth::Verdict::kOk;
    if (f.id == proto::Setpoint::kId && !handshake_done_) return FrameAuth::Verdict::kOk;
    return auth_.check(f, uptime_ms_);
  }

  void start_session() {
    uint8_t key[kSipKeySize];
    hal_.read_key(key);
    ++hellos_;
    auth_.start_session(key, proto::kFingerprint, robot_id_, session());
  }
  uint32_t session() const { return (static_cast<uint32_t>(boot_) << 16) | hellos_; }

  void dispatch(const proto::Frame& f, uint32_t now) {
    const FrameAuth::Verdict auth = authenticate(f);
    if (auth != FrameAuth::Verdict::kOk && f.id != proto::Config::kId) return;
    switch (f.id) {
      case proto::Hello::kId: {
        proto::Hello hello;
        if (!proto::decode(f, &hello)) break;  // cannot fail after the decoder's checks
        handshake_done_ = hello.fingerprint == proto::kFingerprint;
        if (handshake_done_) {
          start_session();
        } else {
          auth_.end_session();
          drive_.stop();
          set_outputs();
        }
        identity_due_ = true;  // sent by poll() as soon as it fits the transmit buffer
        break;
      }
      case proto::Setpoint::kId: {
        proto::raw::Setpoint sp;  // mrad/s, the drive's unit
        if (!proto::decode(f, &sp)) break;  // cannot fail after the decoder's checks
        if (!handshake_done_) {
          count(stats_.motion_refused);
        } else if (proto::first_bad_field(sp) >= 0) {
          count(stats_.bad_setpoints);
        } else {
          drive_.command(sp.left, sp.right, now);
          last_setpoint_seq_ = f.seq;
        }
        break;
      }
      case proto::Stop::kId:
        drive_.stop();
        set_outputs();
        break;
      case proto::Config::kId: {
        // A config whose MAC fails is answered with bad_mac: a host with the wrong key
        // learns it at once. Replays and frames during the back-off get no answer.
        ConfigVerdict v = {proto::ConfigResult::kBadMac, 0xFF};
        if (auth == FrameAuth::Verdict::kOk) {
          proto::raw::Config c;
          if (!proto::decode(f, &c)) break;  // cannot fail after the decoder's checks
          v = check_config(c, baud_);
          if (v.result == proto::ConfigResult::kAccepted) apply(c, now);
        } else if (auth != FrameAuth::Verdict::kBadMac) {
          break;
        }
        proto::ConfigReply reply;
        reply.result = v.result;
        reply.field_index = v.field_index;
        link_.send(hal_, reply);
        break;
      }
      case proto::Ping::kId: {
        proto::Ping ping;
        if (!proto::decode(f, &ping)) break;  // cannot fail after the decoder's checks
        proto::Pong pong;
        pong.token = ping.token;
        pong.uptime_ms = uptime_ms_;
        link_.send(hal_, pong);
        break;
      }
      default:  // a robot-to-host message sent to the robot
        count(stats_.unexpected);
        break;
    }
  }

  void send_identity() {
    proto::Identity id;
    id.robot_id = robot_id_;
    id.fw_major = kFirmwareMajor;
    id.fw_minor = kFirmwareMinor;
    id.fw_patch = kFirmwarePatch;
    id.protocol_version = proto::kProtocolVersion;
    id.fingerprint = proto::kFingerprint;
    id.accepted = handshake_done_ ? 1 : 0;
    id.session = session();  // meaningful only when accepted
    link_.send(hal_, id);
    identity_due_ = false;
  }

  void send_telemetry() {
    proto::raw::Telemetry t;  // integers in the wire's steps: mrad/s, duty * 1e-4
    t.uptime_ms = uptime_ms_;
    t.enc_left = readings_[kLeft].count;
    t.enc_right = readings_[kRight].count;
    t.speed_left = to_speed(drive_.speed(kLeft));
    t.speed_right = to_speed(drive_.speed(kRight));
    t.duty_left = drive_.duty(kLeft);
    t.duty_right = drive_.duty(kRight);
    t.status = status();
    t.last_setpoint_seq = last_setpoint_seq_;
    t.rx_bad_cobs = link_.rejected(proto::Verdict::kBadCobs);
    t.rx_bad_length = link_.rejected(proto::Verdict::kBadLength);
    t.rx_bad_crc = link_.rejected(proto::Verdict::kBadCrc);
    t.rx_unknown_id = link_.rejected(proto::Verdict::kUnknownId);
    t.rx_bad_version = link_.rejected(proto::Verdict::kBadVersion);
    t.rx_bad_mac = auth_.bad_mac();
    t.rx_replayed = auth_.replayed();
    t.loop_overruns = control_.overruns();
    t.battery_mv = hal_.battery_mv();
    t.stack_free = hal_.stack_free();
    link_.send(hal_, t);
  }

  // The estimator saturates at +-32767 mrad/s, the schema's range; -32768 would lose
  // the whole telemetry frame, so it is pulled in by one step.
  static int16_t to_speed(int16_t mrad_s) { return mrad_s < -32767 ? -32767 : mrad_s; }

  static void count(uint16_t& n) {
    if (n != 0xFFFF) ++n;
  }

  Hal hal_;
  uint8_t robot_id_;
  uint32_t baud_;
  proto::raw::Config config_;
  Drive drive_;
  CommandLink link_;
  FrameAuth auth_;
  PeriodicTask control_;
  PeriodicTask telemetry_;
  EncoderReading readings_[kWheels];
  LinkStats stats_;
  uint32_t uptime_ms_;
  uint32_t uptime_mark_us_;
  uint8_t last_setpoint_seq_;
  bool handshake_done_;
  bool identity_due_;  // a hello awaits its identity reply
  uint16_t boot_;
  uint16_t hellos_;  // sessions since reset: the low half of the session nonce
};

}  // namespace mitotiani
