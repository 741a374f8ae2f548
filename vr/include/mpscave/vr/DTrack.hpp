#pragma once
// ART DTrack (DTrack2/3) ASCII output over UDP: the "6d" records of tracked bodies (the head) and the
// "6df2" records of Flysticks (pose, buttons, joystick). Positions arrive in millimetres in the room's
// axes; the source turns them into tracker space (metres, y up).
//
//   6d <n> [id quality][x y z eta theta phi][b0 b1 b2 b3 b4 b5 b6 b7 b8] ...
//   6df2 <defined> <n> [id quality buttons controllers][x y z][b0 ... b8][button words... controllers...]
//
// The rotation b0..b8 is column-wise (R = [b0 b3 b6; b1 b4 b7; b2 b5 b8]). Other record types (fr, ts,
// 3d, 6dcal, gl, 6dmt, ...) are allowed and ignored.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mpscave/vr/Tracking.hpp"

namespace mpscave::vr {

struct DTrackBody {
  int id = 0;
  float quality = 0.0f;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  ///< mm, room axes
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
};

struct DTrackFlystick {
  int id = 0;
  float quality = 0.0f;  ///< negative: not seen by the cameras (buttons still valid)
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
  int buttonCount = 0;
  std::vector<std::uint32_t> buttonWords;  ///< 32 buttons per word
  std::vector<float> controllers;          ///< joystick axes, -1..1
};

struct DTrackFrame {
  std::optional<std::uint64_t> frameCounter;
  std::optional<double> timestamp;
  std::vector<DTrackBody> bodies;
  std::vector<DTrackFlystick> flysticks;
};

enum class PacketFault { None, Garbage, Truncated, Oversized, Absurd };
const char* packetFaultName(PacketFault fault);

struct DTrackParse {
  std::optional<DTrackFrame> frame;  ///< set when fault is None
  PacketFault fault = PacketFault::None;
  std::string detail;  ///< what was wrong, for the log
};

/// Parses one UDP datagram. A packet with any fault is dropped whole; nothing throws.
DTrackParse parseDTrack(std::string_view packet, std::size_t maxBytes = 16384);

struct DTrackSettings {
  enum class RoomUp { Y, Z };
  std::string bind = "127.0.0.1";  ///< the address to listen on ("0.0.0.0": every interface)
  int port = 5000;                 ///< 0: any free port (see DTrackSource::port)
  int headBody = 0;                ///< the 6d body id on the glasses
  int flystick = 0;                ///< the 6df2 id of the wand
  RoomUp roomUp = RoomUp::Z;       ///< DTrack's room calibration: z up ("normal") or y up ("powerwall")
  std::size_t maxPacketBytes = 16384;
};

/// Tracker-space pose (m, y up) of a DTrack pose (mm, room axes).
Pose poseFromDTrack(const Eigen::Vector3f& positionMm, const Eigen::Matrix3f& rotation, DTrackSettings::RoomUp up);

/// Listens for DTrack datagrams; each poll drains what arrived without blocking and keeps the newest
/// head and wand. Malformed, truncated, oversized and absurd packets are counted and dropped.
class DTrackSource final : public TrackingSource {
 public:
  /// Throws std::runtime_error naming the address when the socket cannot be bound.
  explicit DTrackSource(DTrackSettings settings);
  ~DTrackSource() override;
  DTrackSource(const DTrackSource&) = delete;
  DTrackSource& operator=(const DTrackSource&) = delete;

  TrackingSample poll(double now) override;
  std::string description() const override;
  TrackingStats stats() const override { return stats_; }
  int port() const { return port_; }

  /// Applies one datagram as if it had arrived at `now` (what poll does for each one received).
  void receive(std::string_view packet, double now);

 private:
  void countDropped(PacketFault fault, const std::string& detail);
  DTrackSettings settings_;
  int socket_ = -1;
  int port_ = 0;
  TrackingSample latest_;
  TrackingStats stats_;
  std::vector<char> buffer_;
};

}  // namespace mpscave::vr
