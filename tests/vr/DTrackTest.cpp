// The DTrack parser and UDP source: sample datagrams parse to the expected poses and buttons; garbage,
// truncated, oversized and absurd packets are dropped and counted, never a crash.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <random>
#include <thread>

#include "mpscave/vr/DTrack.hpp"

namespace mpscave::vr {
namespace {

/// The sample datagrams of data/dtrack_packets.txt, lines ended by CR LF as DTrack sends them.
std::vector<std::string> samplePackets() {
  std::ifstream in(std::string(MPSCAVE_VR_TEST_DATA) + "/dtrack_packets.txt");
  std::vector<std::string> packets(1);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind('#', 0) == 0) continue;
    if (line == "---") {
      packets.emplace_back();
      continue;
    }
    packets.back() += line + "\r\n";
  }
  return packets;
}

TEST(DTrack, SamplePacketsParseToTheExpectedPosesAndButtons) {
  const auto packets = samplePackets();
  ASSERT_EQ(packets.size(), 2u);
  const DTrackParse first = parseDTrack(packets[0]);
  ASSERT_EQ(first.fault, PacketFault::None) << first.detail;
  EXPECT_EQ(first.frame->frameCounter, 21753u);
  EXPECT_NEAR(*first.frame->timestamp, 39596.024831, 1e-6);
  ASSERT_EQ(first.frame->bodies.size(), 1u);
  ASSERT_EQ(first.frame->flysticks.size(), 1u);
  const DTrackFlystick& stick = first.frame->flysticks[0];
  EXPECT_EQ(stick.buttonCount, 6);
  ASSERT_EQ(stick.buttonWords.size(), 1u);
  EXPECT_EQ(stick.buttonWords[0], 5u);
  ASSERT_EQ(stick.controllers.size(), 2u);
  EXPECT_FLOAT_EQ(stick.controllers[0], 0.5f);
  EXPECT_FLOAT_EQ(stick.controllers[1], -1.0f);

  DTrackSettings settings;
  settings.port = 0;
  DTrackSource source(settings);
  source.receive(packets[0], 1.0);
  TrackingSample s = source.poll(1.0);
  ASSERT_TRUE(s.head);
  // Room (x, y, z) in mm, z up -> tracker (x, z, -y) in m.
  EXPECT_TRUE(s.head->position.isApprox(Eigen::Vector3f(0.120512f, 1.6053f, 0.25f), 1e-5f));
  EXPECT_TRUE(s.head->orientation.isApprox(Eigen::Quaternionf::Identity(), 1e-6f));
  ASSERT_TRUE(s.wand);
  EXPECT_EQ(s.wand->buttons, 5u);
  EXPECT_TRUE(s.wand->joystick.isApprox(Eigen::Vector2f(0.5f, -1.0f)));
  EXPECT_TRUE(s.wand->pose.position.isApprox(Eigen::Vector3f(0.2f, 1.1f, -0.3f), 1e-5f));

  // Packet 2: the head (body 0, listed second) turned 90 degrees left: it now looks along tracker -x.
  source.receive(packets[1], 2.0);
  s = source.poll(2.0);
  EXPECT_DOUBLE_EQ(s.headTime, 2.0);
  EXPECT_TRUE(s.head->position.isApprox(Eigen::Vector3f(0.13f, 1.61f, 0.24f), 1e-5f));
  EXPECT_TRUE((s.head->orientation * Eigen::Vector3f(0, 0, -1)).isApprox(Eigen::Vector3f(-1, 0, 0), 1e-5f));
  // The unseen Flystick keeps its last pose, its buttons are new.
  EXPECT_EQ(s.wand->buttons, 4u);
  EXPECT_TRUE(s.wand->pose.position.isApprox(Eigen::Vector3f(0.2f, 1.1f, -0.3f), 1e-5f));
  EXPECT_EQ(source.stats().used, 2u);
  EXPECT_EQ(source.stats().dropped(), 0u);
}

TEST(DTrack, ASilentTrackerIsHeldThenFallsBackToTheDefaultHead) {
  DTrackSettings settings;
  settings.port = 0;
  DTrackSource source(settings);
  std::vector<std::string> warnings;
  HeadGuard guard(0.5, defaultHeadPose(), [&](const std::string& w) { warnings.push_back(w); });
  source.receive(samplePackets()[0], 10.0);
  const Eigen::Vector3f tracked(0.120512f, 1.6053f, 0.25f);
  EXPECT_TRUE(guard.head(source.poll(10.0), 10.0).position.isApprox(tracked, 1e-5f));
  EXPECT_TRUE(guard.head(source.poll(10.45), 10.45).position.isApprox(tracked, 1e-5f));  // held
  EXPECT_EQ(guard.state(), HeadGuard::State::Held);
  source.receive("fr 9\r\n6d 1 [0 1.0][nan 0 0 0 0 0][1 0 0 0 1 0 0 0 1]\r\n", 10.5);  // dropped: still silent
  EXPECT_TRUE(guard.head(source.poll(10.55), 10.55).position.isApprox(defaultHeadPose().position));
  EXPECT_EQ(guard.state(), HeadGuard::State::Fallback);
  EXPECT_EQ(warnings.size(), 1u);
  source.receive(samplePackets()[1], 11.0);
  EXPECT_TRUE(guard.head(source.poll(11.0), 11.0).position.isApprox(Eigen::Vector3f(0.13f, 1.61f, 0.24f), 1e-5f));
  EXPECT_EQ(source.stats().absurd, 1u);
}

TEST(DTrack, BadPacketsAreDroppedAndCountedByKind) {
  const auto good = samplePackets()[0];
  const std::string body = "6d 1 [0 1.000][1.0 2.0 3.0 0 0 0][1 0 0 0 1 0 0 0 1]\r\n";
  struct Case {
    std::string packet;
    PacketFault fault;
  };
  const std::vector<Case> cases = {
      {"hello world, not a tracker\r\n", PacketFault::Garbage},
      {std::string("fr 1\r\n6d 1 [0 1.000][1 2 \x01\x02 3]"), PacketFault::Garbage},
      {"fr 1\r\n6d 1 [0 1.000][1.0 abc 3.0 0 0 0][1 0 0 0 1 0 0 0 1]\r\n", PacketFault::Garbage},
      {"fr 1\r\n6d 1 [0 1.000 7][1.0 2.0 3.0 0 0 0][1 0 0 0 1 0 0 0 1]\r\n", PacketFault::Garbage},
      {good.substr(0, good.size() / 2), PacketFault::Truncated},
      {"fr 1\r\n6d 2 [0 1.000][1.0 2.0 3.0 0 0 0][1 0 0 0 1 0 0 0 1]\r\n", PacketFault::Truncated},
      {"fr 1\r\n6d 1 [0 1.000][1.0 2.0 3.0 0 0 0][1 0 0 0 1", PacketFault::Truncated},
      {"", PacketFault::Truncated},
      {"fr 1\r\n" + std::string(20000, ' ') + body, PacketFault::Oversized},
      {"fr 1\r\n6d 1 [0 1.000][nan 2.0 3.0 0 0 0][1 0 0 0 1 0 0 0 1]\r\n", PacketFault::Absurd},
      {"fr 1\r\n6d 1 [0 1.000][1e9 2.0 3.0 0 0 0][1 0 0 0 1 0 0 0 1]\r\n", PacketFault::Absurd},
      {"fr 1\r\n6d 1 [0 1.000][1.0 2.0 3.0 0 0 0][2 0 0 0 1 0 0 0 1]\r\n", PacketFault::Absurd},
      {"fr 1\r\n6d 1 [0 1.000][1.0 2.0 3.0 0 0 0][-1 0 0 0 1 0 0 0 1]\r\n", PacketFault::Absurd},  // a mirror
      {"fr 1\r\n6d 1 [0 7.5][1.0 2.0 3.0 0 0 0][1 0 0 0 1 0 0 0 1]\r\n", PacketFault::Absurd},
      {"fr 1\r\n6d 99999999 [0 1.000][1.0 2.0 3.0 0 0 0][1 0 0 0 1 0 0 0 1]\r\n", PacketFault::Absurd},
      {"fr 1\r\n6df2 1 1 [0 1.000 6 2][0 0 0][1 0 0 0 1 0 0 0 1][1 7.5 0]\r\n", PacketFault::Absurd},
  };
  DTrackSettings settings;
  settings.port = 0;
  DTrackSource source(settings);
  std::uint64_t expected[5] = {0, 0, 0, 0, 0};
  for (const auto& c : cases) {
    const DTrackParse p = parseDTrack(c.packet);
    EXPECT_EQ(p.fault, c.fault) << c.packet.substr(0, 80) << " -> " << packetFaultName(p.fault) << ": " << p.detail;
    EXPECT_FALSE(p.frame);
    source.receive(c.packet, 0.5);
    ++expected[static_cast<int>(c.fault)];
  }
  const TrackingStats st = source.stats();
  EXPECT_EQ(st.garbage, expected[static_cast<int>(PacketFault::Garbage)]);
  EXPECT_EQ(st.truncated, expected[static_cast<int>(PacketFault::Truncated)]);
  EXPECT_EQ(st.oversized, expected[static_cast<int>(PacketFault::Oversized)]);
  EXPECT_EQ(st.absurd, expected[static_cast<int>(PacketFault::Absurd)]);
  EXPECT_EQ(st.used, 0u);
  EXPECT_FALSE(source.poll(0.5).head);  // nothing bad got through
  // Unknown but well-formed record types are ignored, not errors.
  EXPECT_EQ(parseDTrack("fr 5\r\n3d 0\r\nfuture 1 [2]\r\n" + body).fault, PacketFault::None);
}

TEST(DTrack, RandomBytesAndCutsNeverCrash) {
  std::mt19937 rng(11);
  const auto good = samplePackets()[0];
  std::size_t accepted = 0;
  for (int i = 0; i < 3000; ++i) {
    std::string p = good;
    switch (i % 3) {
      case 0:
        p = p.substr(0, rng() % p.size());
        break;
      case 1:
        for (int k = 0; k < 3; ++k) p[rng() % p.size()] = static_cast<char>(rng() % 256);
        break;
      default:
        p.assign(rng() % 400, ' ');
        for (char& c : p) c = static_cast<char>(32 + rng() % 95);
    }
    const DTrackParse r = parseDTrack(p);
    accepted += r.fault == PacketFault::None;
    EXPECT_EQ(r.fault == PacketFault::None, r.frame.has_value());
  }
  EXPECT_LT(accepted, 3000u);
}

TEST(DTrack, UdpSourceReadsDatagramsOnLocalhost) {
  DTrackSettings settings;
  settings.port = 0;  // any free port
  settings.maxPacketBytes = 4096;
  DTrackSource source(settings);
  ASSERT_GT(source.port(), 0);
  const int out = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(out, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(source.port()));
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  auto send = [&](const std::string& p) {
    ASSERT_EQ(::sendto(out, p.data(), p.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
              static_cast<ssize_t>(p.size()));
  };
  const auto packets = samplePackets();
  send("garbage!");
  send(std::string(10000, 'x'));  // over the 4096-byte limit
  send(packets[0]);
  TrackingSample s;
  for (int tries = 0; tries < 200 && source.stats().received < 3; ++tries) {
    s = source.poll(0.25);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::close(out);
  ASSERT_TRUE(s.head);
  EXPECT_TRUE(s.head->position.isApprox(Eigen::Vector3f(0.120512f, 1.6053f, 0.25f), 1e-5f));
  EXPECT_EQ(source.stats().received, 3u);
  EXPECT_EQ(source.stats().garbage, 1u);
  EXPECT_EQ(source.stats().oversized, 1u);
  EXPECT_NE(source.description().find("127.0.0.1:" + std::to_string(source.port())), std::string::npos);
}

TEST(DTrack, ABusyPortIsReportedWithTheAddress) {
  DTrackSettings settings;
  settings.port = 0;
  DTrackSource first(settings);
  settings.port = first.port();
  try {
    DTrackSource second(settings);
    ADD_FAILURE() << "two sources bound the same port";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(first.port())), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mpscave::vr
