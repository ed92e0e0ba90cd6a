// Authenticated frames through the whole firmware: a hijacker without the key cannot
// move the robot, replays are refused and counted, repeated failures back off, a host
// with the wrong key hears bad_mac, and a new session voids the old one's frames.
#include <gtest/gtest.h>

#include <vector>

#include "firmware_rig.h"

using namespace mitotiani;
using namespace mitotiani::testing;

namespace {
proto::Setpoint forward() {
  proto::Setpoint sp;
  sp.left = 3.0f;
  sp.right = 3.0f;
  return sp;
}

// The bytes a host put on the wire for m (to replay them later).
template <class M>
std::vector<uint8_t> wire(const M& m, uint8_t seq) {
  uint8_t buf[proto::kMaxWireSize];
  const size_t n = proto::encode(m, seq, buf, sizeof(buf));
  return std::vector<uint8_t>(buf, buf + n);
}
}  // namespace

TEST(FrameAuth, AHijackerWithThePublicFingerprintButNoKeyCannotMoveTheRobot) {
  FirmwareRig rig;
  rig.handshake();  // the hijacker's hello: the fingerprint is public
  for (uint8_t seq = 1; seq <= 3; ++seq) rig.send_unsigned(forward(), seq);  // mac 0
  proto::Setpoint guess = forward();
  guess.mac = 0x12345678u;
  rig.send_unsigned(guess, 4);
  rig.run_for(20000);
  EXPECT_EQ(rig.duty(kLeft), 0);
  EXPECT_FALSE(rig.fw.drive().enabled());
  EXPECT_EQ(rig.fw.auth().bad_mac(), 4u);
}

TEST(FrameAuth, TheRightKeyMovesTheRobot) {
  FirmwareRig rig;
  rig.handshake();
  rig.send(forward(), 1);
  rig.run_for(20000);
  EXPECT_TRUE(rig.fw.drive().enabled());
  EXPECT_GT(rig.duty(kLeft), 0);
  EXPECT_EQ(rig.fw.auth().bad_mac(), 0u);
}

TEST(FrameAuth, AReplayedFrameIsRefusedAndCounted) {
  FirmwareRig rig;
  rig.handshake();
  const std::vector<uint8_t> captured = wire(rig.sign(forward(), 1), 1);
  rig.bytes(captured.data(), captured.size());
  rig.run_for(1000);
  proto::Stop stop;
  rig.send(stop, 2);
  rig.run_for(1000);
  ASSERT_FALSE(rig.fw.drive().enabled());
  rig.bytes(captured.data(), captured.size());  // the attacker plays it back
  rig.run_for(20000);
  EXPECT_FALSE(rig.fw.drive().enabled());
  EXPECT_EQ(rig.fw.auth().replayed(), 1u);
  rig.take<proto::Telemetry>();
  rig.run_for(100000);
  const auto tel = rig.take<proto::Telemetry>();
  ASSERT_FALSE(tel.empty());
  EXPECT_EQ(tel.back().rx_replayed, 1u);
  EXPECT_EQ(tel.back().rx_bad_mac, 0u);
}

TEST(FrameAuth, AFrameOfAnEarlierSessionIsRefused) {
  FirmwareRig rig;
  rig.handshake();
  const std::vector<uint8_t> captured = wire(rig.sign(forward(), 1), 1);
  rig.bytes(captured.data(), captured.size());
  rig.run_for(1000);
  rig.handshake();  // a new session: a new nonce, so a new session key
  rig.send(proto::Stop{}, 0);
  rig.run_for(1000);
  rig.bytes(captured.data(), captured.size());
  rig.run_for(20000);
  EXPECT_FALSE(rig.fw.drive().enabled());
  EXPECT_EQ(rig.fw.auth().bad_mac(), 1u);
}

TEST(FrameAuth, RepeatedFailuresBackOffAndAValidFrameEndsIt) {
  FirmwareRig rig;
  rig.handshake();
  for (uint8_t seq = 1; seq <= FrameAuth::kFailuresBeforeBackoff; ++seq) rig.send_unsigned(forward(), seq);
  rig.run_for(1000);
  EXPECT_TRUE(rig.fw.status() & proto::status::kAuthBackoff);
  rig.send(forward(), 10);  // valid, but inside the first pause: not even checked
  rig.run_for(1000);
  EXPECT_FALSE(rig.fw.drive().enabled());
  EXPECT_EQ(rig.fw.auth().bad_mac(), static_cast<int>(FrameAuth::kFailuresBeforeBackoff));
  rig.run_for(FrameAuth::kFirstBackoffMs * 1000u);
  rig.send(forward(), 11);  // the host goes on after the pause
  rig.run_for(20000);
  EXPECT_TRUE(rig.fw.drive().enabled());
  EXPECT_FALSE(rig.fw.status() & proto::status::kAuthBackoff);
}

TEST(FrameAuth, ThePauseGrowsWithEachFurtherFailureAndAHelloDoesNotResetIt) {
  FirmwareRig rig;
  rig.handshake();
  for (uint8_t seq = 1; seq <= FrameAuth::kFailuresBeforeBackoff; ++seq) rig.send_unsigned(forward(), seq);
  rig.run_for(FrameAuth::kFirstBackoffMs * 1000u + 1000u);
  rig.send_unsigned(forward(), 20);  // a fifth failure: the pause doubles
  rig.run_for(1000);
  rig.handshake();
  rig.send(forward(), 21);
  rig.run_for(FrameAuth::kFirstBackoffMs * 1000u);  // one first pause is not enough now
  EXPECT_FALSE(rig.fw.drive().enabled());
  rig.run_for(FrameAuth::kFirstBackoffMs * 1000u);
  rig.send(forward(), 22);
  rig.run_for(20000);
  EXPECT_TRUE(rig.fw.drive().enabled());
}

TEST(FrameAuth, AConfigWithTheWrongKeyIsAnsweredWithBadMac) {
  FirmwareRig rig;
  rig.hal().key[0] ^= 0x01;  // the robot was given another key than the host's
  rig.handshake();
  rig.hal().key[0] ^= 0x01;  // the rig derived its session key from the host's key
  rig.start_session(rig.take<proto::Identity>().back());
  proto::Config c = default_config();
  c.kp = 0.1f;
  rig.send(c, 1);
  rig.run_for(1000);
  const auto replies = rig.take<proto::ConfigReply>();
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].result, proto::ConfigResult::kBadMac);
  EXPECT_NE(rig.fw.config().kp, f32_bits(0.1f));
}
