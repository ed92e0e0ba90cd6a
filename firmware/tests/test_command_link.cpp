// The command link through the whole firmware: dispatch, handshake gating, config
// validation, telemetry rate, ping, reject counters, stop and reset.
#include <gtest/gtest.h>

#include <string.h>

#include "firmware_rig.h"

using namespace mitotiani;
using namespace mitotiani::testing;

TEST(CommandLink, HelloWithOurFingerprintIsAcceptedWithIdentity) {
  FirmwareRig rig(7);
  rig.handshake();
  const auto ids = rig.take<proto::Identity>();
  ASSERT_EQ(ids.size(), 1u);
  EXPECT_EQ(ids[0].robot_id, 7);
  EXPECT_EQ(ids[0].fingerprint, proto::kFingerprint);
  EXPECT_EQ(ids[0].accepted, 1);
  EXPECT_TRUE(rig.fw.status() & proto::status::kHandshakeDone);
}

TEST(CommandLink, HelloWithAnotherFingerprintIsRefusedAndMotionStaysOff) {
  FirmwareRig rig;
  rig.send(proto::Hello{proto::kFingerprint ^ 1u});
  rig.run_for(1000);
  const auto ids = rig.take<proto::Identity>();
  ASSERT_EQ(ids.size(), 1u);
  EXPECT_EQ(ids[0].accepted, 0);
  EXPECT_EQ(ids[0].fingerprint, proto::kFingerprint);  // the host can name both
  rig.send(proto::Setpoint{5.0f, 5.0f});
  rig.run_for(50000);
  EXPECT_EQ(rig.duty(kLeft), 0);
  EXPECT_EQ(rig.fw.stats().motion_refused, 1);
  EXPECT_FALSE(rig.fw.status() & proto::status::kMotorsEnabled);
}

TEST(CommandLink, SetpointBeforeHandshakeIsRefused) {
  FirmwareRig rig;
  for (int i = 0; i < 5; ++i) {
    rig.send(proto::Setpoint{3.0f, -3.0f}, static_cast<uint8_t>(i));
    rig.run_for(20000);
  }
  EXPECT_EQ(rig.duty(kLeft), 0);
  EXPECT_EQ(rig.duty(kRight), 0);
  EXPECT_EQ(rig.fw.stats().motion_refused, 5);
}

TEST(CommandLink, SetpointAfterHandshakeDrivesTheMotors) {
  FirmwareRig rig;
  rig.handshake();
  rig.send(proto::Setpoint{3.0f, -3.0f}, 42);
  rig.run_for(50000);
  EXPECT_GT(rig.duty(kLeft), 0);
  EXPECT_LT(rig.duty(kRight), 0);
  EXPECT_TRUE(rig.fw.status() & proto::status::kMotorsEnabled);
  const auto tel = rig.take<proto::Telemetry>();
  ASSERT_FALSE(tel.empty());
  EXPECT_EQ(tel.back().last_setpoint_seq, 42);
}

TEST(CommandLink, StopTurnsTheMotorsOffAndTheNextSetpointRestarts) {
  FirmwareRig rig;
  rig.handshake();
  rig.send(proto::Setpoint{3.0f, 3.0f});
  rig.run_for(30000);
  rig.send(proto::Stop{});
  rig.run_for(1000);
  EXPECT_EQ(rig.duty(kLeft), 0);
  EXPECT_FALSE(rig.fw.status() & proto::status::kWatchdogStop);
  rig.send(proto::Setpoint{3.0f, 3.0f});
  rig.run_for(30000);
  EXPECT_GT(rig.duty(kLeft), 0);
}

TEST(CommandLink, LinkSilenceStopsTheMotorsAndSetsTheFlag) {
  FirmwareRig rig;
  rig.handshake();
  rig.send(proto::Setpoint{3.0f, 3.0f});
  rig.run_for(200);
  const uint32_t sent = rig.hal().now_us;
  rig.run_for(20000);
  ASSERT_NE(rig.duty(kLeft), 0);
  while (rig.duty(kLeft) != 0 && rig.hal().now_us - sent < 2000000u) rig.run_for(1000);
  EXPECT_LE(rig.hal().now_us - sent, defaults::kWatchdogMs * 1000u);
  EXPECT_TRUE(rig.fw.status() & proto::status::kWatchdogStop);
}

TEST(CommandLink, ValidConfigIsAcceptedAndApplied) {
  FirmwareRig rig;
  rig.handshake();  // a config is authenticated: it needs a session
  proto::Config c = default_config();
  c.kp = 0.1f;
  c.max_wheel_speed = 4.0f;
  rig.send(c);
  rig.run_for(1000);
  const auto replies = rig.take<proto::ConfigReply>();
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].result, proto::ConfigResult::kAccepted);
  EXPECT_EQ(replies[0].field_index, 255);
  EXPECT_EQ(rig.fw.config().kp, f32_bits(0.1f));
  EXPECT_EQ(rig.fw.drive().max_speed(), 4000);
}

namespace {
struct BadConfig {
  const char* what;
  void (*spoil)(proto::Config&);
  proto::ConfigResult result;
  uint8_t field;
};

const BadConfig kBadConfigs[] = {
    {"kp too large", [](proto::Config& c) { c.kp = 11.0f; }, proto::ConfigResult::kOutOfRange, 0},
    {"negative ki", [](proto::Config& c) { c.ki = -0.5f; }, proto::ConfigResult::kOutOfRange, 1},
    {"NaN kd", [](proto::Config& c) { c.kd = NAN; }, proto::ConfigResult::kNotFinite, 2},
    {"infinite kff", [](proto::Config& c) { c.kff = INFINITY; }, proto::ConfigResult::kNotFinite, 3},
    {"speed limit 0", [](proto::Config& c) { c.max_wheel_speed = 0.0f; }, proto::ConfigResult::kOutOfRange, 4},
    {"watchdog 10 ms", [](proto::Config& c) { c.watchdog_ms = 10; }, proto::ConfigResult::kOutOfRange, 6},
    {"telemetry 51 Hz", [](proto::Config& c) { c.telemetry_hz = 51; }, proto::ConfigResult::kOutOfRange, 7},
    // The gains are checked on their bits (ordered keys): the edges a key could get wrong.
    {"kp one ulp above 10", [](proto::Config& c) { c.kp = nextafterf(10.0f, 11.0f); }, proto::ConfigResult::kOutOfRange, 0},
    {"smallest negative ki", [](proto::Config& c) { c.ki = -1e-45f; }, proto::ConfigResult::kOutOfRange, 1},
    {"negative NaN kd", [](proto::Config& c) { c.kd = -NAN; }, proto::ConfigResult::kNotFinite, 2},
    {"negative infinite kff", [](proto::Config& c) { c.kff = -INFINITY; }, proto::ConfigResult::kNotFinite, 3},
};
}  // namespace

TEST(CommandLink, BadConfigIsRejectedNamingTheFieldAndTheOldValuesStay) {
  for (const BadConfig& bad : kBadConfigs) {
    FirmwareRig rig;
    rig.handshake();  // a config is authenticated: it needs a session
    proto::Config good = default_config();
    good.kp = 0.2f;
    rig.send(good);
    rig.run_for(1000);
    rig.take<proto::ConfigReply>();

    proto::Config c = default_config();
    c.kp = 0.3f;  // a valid change that must NOT be applied with the bad field
    bad.spoil(c);
    // Laid out by hand, past the encoder's range check: a buggy or hostile host.
    uint8_t p[proto::Config::kPayloadSize];
    memcpy(p + 0, &c.kp, 4);
    memcpy(p + 4, &c.ki, 4);
    memcpy(p + 8, &c.kd, 4);
    memcpy(p + 12, &c.kff, 4);
    const uint16_t speed = static_cast<uint16_t>(lroundf(c.max_wheel_speed * 1000.0f));
    const uint16_t accel = static_cast<uint16_t>(lroundf(c.max_wheel_accel * 10.0f));
    memcpy(p + 16, &speed, 2);
    memcpy(p + 18, &accel, 2);
    memcpy(p + 20, &c.watchdog_ms, 2);
    p[22] = c.telemetry_hz;
    rig.sign_payload(proto::Config::kId, 0, p, sizeof(p));
    rig.raw_frame(proto::kProtocolVersion, proto::Config::kId, p, sizeof(p));
    rig.run_for(1000);

    const auto replies = rig.take<proto::ConfigReply>();
    ASSERT_EQ(replies.size(), 1u) << bad.what;
    EXPECT_EQ(replies[0].result, bad.result) << bad.what;
    EXPECT_EQ(replies[0].field_index, bad.field) << bad.what;
    EXPECT_EQ(rig.fw.config().kp, f32_bits(0.2f)) << bad.what;  // the old configuration stays
  }
}

TEST(CommandLink, GainsAtTheirBoundsAndNegativeZeroAreAccepted) {
  // As the float comparisons of the schema's range would: -0.0 >= 0.0, and 10.0 <= 10.0.
  FirmwareRig rig;
  rig.handshake();  // a config is authenticated: it needs a session
  proto::Config c = default_config();
  c.kp = 10.0f;
  c.ki = 100.0f;
  c.kd = -0.0f;
  c.kff = 1.0f;
  rig.send(c);
  rig.run_for(1000);
  const auto replies = rig.take<proto::ConfigReply>();
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].result, proto::ConfigResult::kAccepted);
  EXPECT_EQ(rig.fw.config().kp, f32_bits(10.0f));
  // pid.h's formats: kp * 10 in Q8; ki * 10 * dt * 256 (the integral's fraction) in Q8
  EXPECT_EQ(rig.fw.drive().tuning().p.mantissa(), 10 * 10 * 256);
  EXPECT_EQ(rig.fw.drive().tuning().i.mantissa(), lround(100.0 * 10.0 / defaults::kPidRateHz * 256.0 * 256.0));
  EXPECT_TRUE(rig.fw.drive().tuning().d.is_zero());
  EXPECT_EQ(rig.fw.drive().tuning().ff.mantissa(), 2560);
}

TEST(CommandLink, TelemetryTheLinkCannotCarryIsInconsistent) {
  FirmwareRig rig(1, 9600);  // 9600 baud: ~10 telemetry frames/s at most
  rig.handshake();  // a config is authenticated: it needs a session
  proto::Config c = default_config();
  c.telemetry_hz = 30;
  rig.send(c);
  rig.run_for(1000);
  const auto replies = rig.take<proto::ConfigReply>();
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].result, proto::ConfigResult::kInconsistent);
  EXPECT_EQ(replies[0].field_index, 7);
  EXPECT_EQ(rig.fw.config().telemetry_hz, defaults::kTelemetryHz);
}

TEST(CommandLink, TelemetryComesAtTheConfiguredRate) {
  for (uint8_t hz : {0, 5, 20, 50}) {
    FirmwareRig rig;
    rig.handshake();  // a config is authenticated: it needs a session
    proto::Config c = default_config();
    c.telemetry_hz = hz;
    rig.send(c);
    rig.run_for(1000);
    rig.take<proto::Telemetry>();
    rig.run_for(2000000);
    const auto tel = rig.take<proto::Telemetry>();
    EXPECT_NEAR(static_cast<double>(tel.size()), 2.0 * hz, 1.0) << int(hz) << " Hz";
  }
}

TEST(CommandLink, PingIsAnsweredWithTheToken) {
  FirmwareRig rig;
  rig.run_for(123000);
  rig.send(proto::Ping{0xDEADBEEFu});
  rig.run_for(1000);
  const auto pongs = rig.take<proto::Pong>();
  ASSERT_EQ(pongs.size(), 1u);
  EXPECT_EQ(pongs[0].token, 0xDEADBEEFu);
  EXPECT_NEAR(pongs[0].uptime_ms, 123.0, 1.0);
}

TEST(CommandLink, RejectedFramesAreCountedByReason) {
  FirmwareRig rig;
  const uint8_t token[4] = {1, 2, 3, 4};
  rig.raw_frame(proto::kProtocolVersion, proto::Ping::kId, token, 4, /*bad_crc=*/true);
  rig.raw_frame(proto::kProtocolVersion, proto::Ping::kId, token, 4, true);
  rig.raw_frame(proto::kProtocolVersion + 1, proto::Ping::kId, token, 4);
  rig.raw_frame(proto::kProtocolVersion, 200, token, 4);
  rig.raw_frame(proto::kProtocolVersion, proto::Ping::kId, token, 3);  // wrong size for its id
  const uint8_t bad_cobs[] = {0x05, 0x01, 0x00};  // the code promises 4 bytes, 1 follows
  rig.bytes(bad_cobs, sizeof(bad_cobs));
  rig.run_for(60000);
  const auto tel = rig.take<proto::Telemetry>();
  ASSERT_FALSE(tel.empty());
  EXPECT_EQ(tel.back().rx_bad_crc, 2);
  EXPECT_EQ(tel.back().rx_bad_version, 1);
  EXPECT_EQ(tel.back().rx_unknown_id, 1);
  EXPECT_EQ(tel.back().rx_bad_length, 1);
  EXPECT_EQ(tel.back().rx_bad_cobs, 1);
  EXPECT_EQ(rig.fw.link().frames_ok(), 0);
  EXPECT_TRUE(rig.take<proto::Pong>().empty());
}

TEST(CommandLink, SaturatedTelemetryStillEncodes) {
  FirmwareRig rig;
  rig.handshake();
  rig.take<proto::Telemetry>();
  rig.send(proto::Setpoint{25.0f, -25.0f});
  rig.run_for(100000);  // wheels do not turn in this rig: the PIDs saturate
  const auto tel = rig.take<proto::Telemetry>();
  ASSERT_GE(tel.size(), 1u);
  EXPECT_NEAR(tel.back().duty_left, 1.0f, 1e-4f);
  EXPECT_NEAR(tel.back().duty_right, -1.0f, 1e-4f);
  EXPECT_TRUE(tel.back().status & proto::status::kSaturatedLeft);
}

TEST(CommandLink, ResetLeavesTheMotorsOffUntilANewHandshake) {
  FirmwareRig rig;
  rig.handshake();
  rig.send(proto::Setpoint{3.0f, 3.0f});
  rig.run_for(30000);
  ASSERT_GT(rig.duty(kLeft), 0);
  rig.hal().reset();
  rig.fw.begin(7);
  rig.replies.clear();
  rig.send(proto::Setpoint{3.0f, 3.0f});
  rig.run_for(30000);
  EXPECT_EQ(rig.duty(kLeft), 0);
  EXPECT_FALSE(rig.fw.handshake_done());
}
