#include "mpscave/vr/DTrack.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace mpscave::vr {

namespace {

constexpr float kMaxPositionMm = 1e5f;  // 100 m from the room's origin
constexpr int kMaxRecords = 1000;

struct Fault {
  PacketFault fault;
  std::string detail;
};

/// Reads one line's bracketed groups of numbers.
class LineReader {
 public:
  LineReader(std::string_view line, int lineNumber) : s_(line), line_(lineNumber) {}

  std::string_view word() {
    skip();
    const std::size_t start = pos_;
    while (pos_ < s_.size() && s_[pos_] != ' ' && s_[pos_] != '\t' && s_[pos_] != '[') ++pos_;
    return s_.substr(start, pos_ - start);
  }

  double number() {
    skip();
    if (pos_ >= s_.size()) throw Fault{PacketFault::Truncated, where() + "ends where a number was expected"};
    const std::size_t start = pos_;
    while (pos_ < s_.size() && s_[pos_] != ' ' && s_[pos_] != '\t' && s_[pos_] != ']' && s_[pos_] != '[') ++pos_;
    const std::string_view token = s_.substr(start, pos_ - start);
    double x = 0.0;
    const auto r = std::from_chars(token.data(), token.data() + token.size(), x);
    if (r.ec != std::errc() || r.ptr != token.data() + token.size())
      throw Fault{PacketFault::Garbage, where() + "\"" + std::string(token) + "\" is not a number"};
    if (!std::isfinite(x)) throw Fault{PacketFault::Absurd, where() + "a value is " + std::string(token)};
    return x;
  }

  int integer(int min, int max, const char* what) {
    const double x = number();
    if (x != std::floor(x)) throw Fault{PacketFault::Garbage, where() + what + " is not an integer"};
    if (x < min || x > max) {
      std::ostringstream s;
      s << where() << what << " " << x << " is outside " << min << ".." << max;
      throw Fault{PacketFault::Absurd, s.str()};
    }
    return static_cast<int>(x);
  }

  /// "[a b c ...]" with exactly n numbers.
  std::vector<double> group(std::size_t n) {
    skip();
    if (pos_ >= s_.size()) throw Fault{PacketFault::Truncated, where() + "fewer records than announced"};
    if (s_[pos_] != '[') throw Fault{PacketFault::Garbage, where() + "expected '['"};
    ++pos_;
    std::vector<double> v;
    for (std::size_t i = 0; i < n; ++i) v.push_back(number());
    skip();
    if (pos_ >= s_.size()) throw Fault{PacketFault::Truncated, where() + "a record is cut off"};
    if (s_[pos_] != ']') throw Fault{PacketFault::Garbage, where() + "a record has more values than its kind"};
    ++pos_;
    return v;
  }

  void end() {
    skip();
    if (pos_ < s_.size()) throw Fault{PacketFault::Garbage, where() + "more records than announced"};
  }

 private:
  void skip() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t')) ++pos_;
  }
  std::string where() const { return "line " + std::to_string(line_) + ": "; }
  std::string_view s_;
  int line_;
  std::size_t pos_ = 0;
};

Eigen::Matrix3f rotationFrom(const std::vector<double>& b, int line) {
  Eigen::Matrix3f r;
  for (int c = 0; c < 3; ++c)
    for (int row = 0; row < 3; ++row) r(row, c) = static_cast<float>(b[static_cast<std::size_t>(3 * c + row)]);
  const float error = (r.transpose() * r - Eigen::Matrix3f::Identity()).cwiseAbs().maxCoeff();
  if (!(error < 0.02f) || !(r.determinant() > 0.0f))
    throw Fault{PacketFault::Absurd, "line " + std::to_string(line) + ": the rotation matrix is not a rotation"};
  return r;
}

Eigen::Vector3f positionFrom(const std::vector<double>& v, int line) {
  const Eigen::Vector3f p(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
  if (!(p.cwiseAbs().maxCoeff() <= kMaxPositionMm))
    throw Fault{PacketFault::Absurd, "line " + std::to_string(line) + ": a position is more than 100 m away"};
  return p;
}

float qualityFrom(double q, int line) {
  if (q < -1.001 || q > 1.001)
    throw Fault{PacketFault::Absurd, "line " + std::to_string(line) + ": quality outside -1..1"};
  return static_cast<float>(q);
}

void parse6d(LineReader& r, int line, DTrackFrame& f) {
  const int n = r.integer(0, kMaxRecords, "the body count");
  for (int i = 0; i < n; ++i) {
    const auto head = r.group(2);
    const auto pos = r.group(6);
    const auto rot = r.group(9);
    DTrackBody b;
    if (head[0] < 0 || head[0] > 1e6 || head[0] != std::floor(head[0]))
      throw Fault{PacketFault::Absurd, "line " + std::to_string(line) + ": a body id is not a small integer"};
    b.id = static_cast<int>(head[0]);
    b.quality = qualityFrom(head[1], line);
    b.position = positionFrom(pos, line);
    b.rotation = rotationFrom(rot, line);
    f.bodies.push_back(b);
  }
  r.end();
}

void parse6df2(LineReader& r, int line, DTrackFrame& f) {
  r.integer(0, kMaxRecords, "the number of defined Flysticks");
  const int n = r.integer(0, kMaxRecords, "the Flystick count");
  for (int i = 0; i < n; ++i) {
    const auto head = r.group(4);
    for (int k : {0, 2, 3})
      if (head[static_cast<std::size_t>(k)] < 0 || head[static_cast<std::size_t>(k)] != std::floor(head[static_cast<std::size_t>(k)]))
        throw Fault{PacketFault::Absurd, "line " + std::to_string(line) + ": a Flystick id or count is not a small integer"};
    if (head[0] > 1e6 || head[2] > 256 || head[3] > 64)
      throw Fault{PacketFault::Absurd, "line " + std::to_string(line) + ": a Flystick announces too many buttons or controllers"};
    DTrackFlystick s;
    s.id = static_cast<int>(head[0]);
    s.quality = qualityFrom(head[1], line);
    s.buttonCount = static_cast<int>(head[2]);
    const int controllers = static_cast<int>(head[3]);
    const auto pos = r.group(3);
    const auto rot = r.group(9);
    if (s.quality >= 0.0f) {  // an unseen Flystick reports zeros for its pose, and its buttons still
      s.position = positionFrom(pos, line);
      s.rotation = rotationFrom(rot, line);
    }
    const std::size_t words = static_cast<std::size_t>((s.buttonCount + 31) / 32);
    const auto rest = r.group(words + static_cast<std::size_t>(controllers));
    for (std::size_t w = 0; w < words; ++w) {
      if (rest[w] < 0 || rest[w] > 4294967295.0 || rest[w] != std::floor(rest[w]))
        throw Fault{PacketFault::Absurd, "line " + std::to_string(line) + ": a button word is not a 32-bit mask"};
      s.buttonWords.push_back(static_cast<std::uint32_t>(rest[w]));
    }
    for (int c = 0; c < controllers; ++c) {
      const double v = rest[words + static_cast<std::size_t>(c)];
      if (v < -1.01 || v > 1.01)
        throw Fault{PacketFault::Absurd, "line " + std::to_string(line) + ": a controller value is outside -1..1"};
      s.controllers.push_back(static_cast<float>(v));
    }
    f.flysticks.push_back(s);
  }
  r.end();
}

bool isIgnoredRecord(std::string_view w) {
  for (const char* known : {"ts", "ts2", "3d", "6dcal", "6df", "6dmt", "6dmt2", "6dmtr", "gl", "6di", "6dj", "6dr"})
    if (w == known) return true;
  return false;
}

}  // namespace

const char* packetFaultName(PacketFault fault) {
  switch (fault) {
    case PacketFault::None:
      return "none";
    case PacketFault::Garbage:
      return "garbage";
    case PacketFault::Truncated:
      return "truncated";
    case PacketFault::Oversized:
      return "oversized";
    case PacketFault::Absurd:
      return "absurd";
  }
  return "?";
}

DTrackParse parseDTrack(std::string_view packet, std::size_t maxBytes) {
  DTrackParse out;
  if (packet.size() > maxBytes) {
    out.fault = PacketFault::Oversized;
    out.detail = std::to_string(packet.size()) + " bytes (at most " + std::to_string(maxBytes) + ")";
    return out;
  }
  for (const char c : packet) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && c != '\n' && c != '\r' && c != '\t') || u >= 0x7f) {
      out.fault = PacketFault::Garbage;
      out.detail = "binary bytes in an ASCII packet";
      return out;
    }
  }
  DTrackFrame frame;
  bool known = false;
  try {
    int lineNumber = 0;
    std::size_t start = 0;
    while (start < packet.size()) {
      std::size_t end = packet.find('\n', start);
      if (end == std::string_view::npos) end = packet.size();
      std::string_view line = packet.substr(start, end - start);
      start = end + 1;
      ++lineNumber;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      LineReader r(line, lineNumber);
      const std::string_view kind = r.word();
      if (kind.empty()) continue;
      if (kind == "fr") {
        frame.frameCounter = static_cast<std::uint64_t>(r.integer(0, 2147483647, "the frame counter"));
        r.end();
        known = true;
      } else if (kind == "6d") {
        parse6d(r, lineNumber, frame);
        known = true;
      } else if (kind == "6df2") {
        parse6df2(r, lineNumber, frame);
        known = true;
      } else if (kind == "ts") {
        frame.timestamp = r.number();
      } else if (!isIgnoredRecord(kind)) {
        bool word = true;
        for (const char c : kind) word = word && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
        if (!word) throw Fault{PacketFault::Garbage, "line " + std::to_string(lineNumber) + ": not a DTrack record"};
      }
    }
  } catch (const Fault& f) {
    out.fault = f.fault;
    out.detail = f.detail;
    return out;
  }
  if (!known) {
    out.fault = packet.empty() ? PacketFault::Truncated : PacketFault::Garbage;
    out.detail = packet.empty() ? "empty packet" : "no fr, 6d or 6df2 record";
    return out;
  }
  out.frame = std::move(frame);
  return out;
}

Pose poseFromDTrack(const Eigen::Vector3f& positionMm, const Eigen::Matrix3f& rotation, DTrackSettings::RoomUp up) {
  // Tracker axes from the room's: z-up rooms have their floor in x-y with +y ahead (tracker -z).
  Eigen::Matrix3f c = Eigen::Matrix3f::Identity();
  if (up == DTrackSettings::RoomUp::Z) c << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return poseFromRotation(c * rotation * c.transpose(), 0.001f * (c * positionMm));
}

DTrackSource::DTrackSource(DTrackSettings settings) : settings_(std::move(settings)), buffer_(65536) {
  const std::string address = settings_.bind + ":" + std::to_string(settings_.port);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(settings_.port));
  if (inet_pton(AF_INET, settings_.bind.c_str(), &a.sin_addr) != 1)
    throw std::runtime_error("DTrack: \"" + settings_.bind + "\" is not an IPv4 address");
  socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (socket_ < 0) throw std::runtime_error(std::string("DTrack: socket() failed: ") + std::strerror(errno));
  // No SO_REUSEADDR: a second listener on the same port would silently take packets from the first.
  if (::bind(socket_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int e = errno;
    ::close(socket_);
    throw std::runtime_error("DTrack: cannot listen on UDP " + address + ": " + std::strerror(e));
  }
  socklen_t len = sizeof a;
  ::getsockname(socket_, reinterpret_cast<sockaddr*>(&a), &len);
  port_ = ntohs(a.sin_port);
}

DTrackSource::~DTrackSource() {
  if (socket_ >= 0) ::close(socket_);
}

void DTrackSource::countDropped(PacketFault fault, const std::string& detail) {
  std::uint64_t* counter[] = {nullptr, &stats_.garbage, &stats_.truncated, &stats_.oversized, &stats_.absurd};
  ++*counter[static_cast<int>(fault)];
  stats_.lastProblem = std::string(packetFaultName(fault)) + ": " + detail;
}

void DTrackSource::receive(std::string_view packet, double now) {
  ++stats_.received;
  const DTrackParse p = parseDTrack(packet, settings_.maxPacketBytes);
  if (p.fault != PacketFault::None) {
    countDropped(p.fault, p.detail);
    return;
  }
  ++stats_.used;
  for (const auto& b : p.frame->bodies)
    if (b.id == settings_.headBody) {
      latest_.head = poseFromDTrack(b.position, b.rotation, settings_.roomUp);
      latest_.headTime = now;
    }
  for (const auto& s : p.frame->flysticks)
    if (s.id == settings_.flystick) {
      WandState w = latest_.wand.value_or(WandState{});
      if (s.quality >= 0.0f) w.pose = poseFromDTrack(s.position, s.rotation, settings_.roomUp);
      w.buttons = s.buttonWords.empty() ? 0u : s.buttonWords[0];
      w.joystick = {s.controllers.size() > 0 ? s.controllers[0] : 0.0f, s.controllers.size() > 1 ? s.controllers[1] : 0.0f};
      latest_.wand = w;
      latest_.wandTime = now;
    }
}

TrackingSample DTrackSource::poll(double now) {
  while (true) {
    const ssize_t n = ::recv(socket_, buffer_.data(), buffer_.size(), MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0) break;  // EAGAIN: drained (other errors: try again next frame)
    const auto size = static_cast<std::size_t>(n);
    if (size > buffer_.size()) {  // larger than any UDP payload we keep
      ++stats_.received;
      countDropped(PacketFault::Oversized, std::to_string(size) + " bytes");
      continue;
    }
    receive(std::string_view(buffer_.data(), size), now);
  }
  return latest_;
}

std::string DTrackSource::description() const {
  return "DTrack on UDP " + settings_.bind + ":" + std::to_string(port_) + " (head body " +
         std::to_string(settings_.headBody) + ", Flystick " + std::to_string(settings_.flystick) + ")";
}

}  // namespace mpscave::vr
