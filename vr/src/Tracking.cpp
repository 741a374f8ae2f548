#include "mpscave/vr/Tracking.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "JsonReader.hpp"
#include "mpscave/vr/DTrack.hpp"
#include "mpscave/vr/Errors.hpp"

namespace mpscave::vr {

using detail::json;
using detail::JsonObject;

namespace {

constexpr char kLogHeader[] = "# mpscave tracking log v1";
constexpr char kLogColumns[] =
    "time,head_time,head_x,head_y,head_z,head_qw,head_qx,head_qy,head_qz,"
    "wand_time,wand_x,wand_y,wand_z,wand_qw,wand_qx,wand_qy,wand_qz,buttons,joystick_x,joystick_y";
constexpr int kLogFields = 20;

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double csvNumber(const std::string& field, const std::string& file, int line, const char* column) {
  char* end = nullptr;
  const double x = std::strtod(field.c_str(), &end);
  if (field.empty() || end != field.c_str() + field.size() || !std::isfinite(x))
    throw ConfigError(file, "line " + std::to_string(line),
                      std::string("column ") + column + ": expected a number, got \"" + field + "\"");
  return x;
}

Pose readPoseJson(const JsonObject& o) {
  Pose p;
  p.position = o.vector3("position");
  const Eigen::Vector3f ypr = o.vector3("yaw_pitch_roll", Eigen::Vector3f::Zero());
  p.orientation = yawPitchRoll(ypr[0], ypr[1], ypr[2]);
  return p;
}

std::vector<Keyframe> keyframesFromJson(const JsonObject& o) {
  const json& keys = o.array("keyframes");
  std::vector<Keyframe> out;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const JsonObject k(keys[i], o.at("keyframes") + "/" + std::to_string(i), o.file(),
                       {"time", "position", "yaw_pitch_roll"});
    out.push_back({k.number("time", 0.0, 1e7), readPoseJson(k)});
    if (out.size() > 1 && !(out.back().time > out[out.size() - 2].time))
      k.fail(k.at("time"), "keyframe times must increase");
  }
  if (out.empty()) o.fail(o.at("keyframes"), "a path needs at least one keyframe");
  return out;
}

std::vector<Keyframe> keyframesFromCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open the path file");
  std::vector<Keyframe> out;
  std::string line;
  int n = 0;
  const char* columns[] = {"time", "x", "y", "z", "yaw", "pitch", "roll"};
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const auto f = splitCsv(line);
    if (n == 1 || (out.empty() && !f.empty() && f[0] == "time")) {
      if (f.size() != 7 || f[0] != "time")
        throw ConfigError(path, "line " + std::to_string(n), "expected the header time,x,y,z,yaw,pitch,roll");
      continue;
    }
    if (f.size() != 7)
      throw ConfigError(path, "line " + std::to_string(n),
                        "expected 7 columns (time,x,y,z,yaw,pitch,roll), got " + std::to_string(f.size()));
    double v[7];
    for (int i = 0; i < 7; ++i) v[i] = csvNumber(f[static_cast<std::size_t>(i)], path, n, columns[i]);
    Keyframe k;
    k.time = v[0];
    k.pose.position = Eigen::Vector3d(v[1], v[2], v[3]).cast<float>();
    k.pose.orientation = yawPitchRoll(static_cast<float>(v[4]), static_cast<float>(v[5]), static_cast<float>(v[6]));
    if (!out.empty() && !(k.time > out.back().time))
      throw ConfigError(path, "line " + std::to_string(n), "keyframe times must increase");
    out.push_back(k);
  }
  if (out.empty()) throw ConfigError(path, "", "a path needs at least one keyframe");
  return out;
}

std::string formatPose(const Pose& p) {
  std::ostringstream s;  // 9 digits: floats read back exactly, so a replay draws the same pixels
  s << std::setprecision(9) << p.position.x() << ',' << p.position.y() << ',' << p.position.z() << ','
    << p.orientation.w() << ',' << p.orientation.x() << ',' << p.orientation.y() << ',' << p.orientation.z();
  return s.str();
}

Pose parsePose(const std::vector<std::string>& f, std::size_t at, const std::string& file, int line) {
  double v[7];
  static const char* names[] = {"x", "y", "z", "qw", "qx", "qy", "qz"};
  for (std::size_t i = 0; i < 7; ++i) v[i] = csvNumber(f[at + i], file, line, names[i]);
  Pose p;
  p.position = Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
  Eigen::Quaternionf q(static_cast<float>(v[3]), static_cast<float>(v[4]), static_cast<float>(v[5]),
                       static_cast<float>(v[6]));
  if (!(std::abs(q.norm() - 1.0f) < 1e-3f))
    throw ConfigError(file, "line " + std::to_string(line), "orientation is not a unit quaternion");
  p.orientation = q.normalized();
  return p;
}

bool allEmpty(const std::vector<std::string>& f, std::size_t from, std::size_t count) {
  for (std::size_t i = from; i < from + count; ++i)
    if (!f[i].empty()) return false;
  return true;
}

}  // namespace

// --- fixed -----------------------------------------------------------------------------------------

TrackingSample FixedSource::poll(double now) { return {head_, now, std::nullopt, 0.0}; }

std::string FixedSource::description() const {
  std::ostringstream s;
  s << "fixed head at (" << head_.position.x() << ", " << head_.position.y() << ", " << head_.position.z()
    << ") m";
  return s.str();
}

// --- scripted path ---------------------------------------------------------------------------------

PathSource::PathSource(std::vector<Keyframe> keys, Interpolation interpolation, bool loop)
    : keys_(std::move(keys)), interpolation_(interpolation), loop_(loop) {
  if (keys_.empty()) throw std::invalid_argument("PathSource: no keyframes");
  std::ostringstream s;
  s << "scripted path, " << keys_.size() << " keyframes over " << duration() << " s"
    << (interpolation_ == Interpolation::Smooth ? ", smooth" : ", linear") << (loop_ ? ", looped" : "");
  description_ = s.str();
}

std::unique_ptr<PathSource> PathSource::load(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".csv") return std::make_unique<PathSource>(keyframesFromCsv(path), Interpolation::Linear, false);
  const json root = detail::readJsonFile(path);
  const JsonObject o(root, "", path, {"version", "type", "interpolation", "loop", "keyframes", "hold_seconds", "fallback"});
  o.integer("version", 1, 1);
  if (o.has("type")) o.word("type", {"path"});
  const auto interp = o.word("interpolation", {"linear", "smooth"}, std::string("smooth"));
  return std::make_unique<PathSource>(keyframesFromJson(o), interp == "smooth" ? Interpolation::Smooth : Interpolation::Linear,
                                      o.boolean("loop", false));
}

Pose PathSource::at(double time) const {
  if (keys_.size() == 1) return keys_.front().pose;
  const double t0 = keys_.front().time, t1 = keys_.back().time;
  double t = time;
  if (loop_ && t1 > t0) t = t0 + std::fmod(std::fmod(t - t0, t1 - t0) + (t1 - t0), t1 - t0);
  if (t <= t0) return keys_.front().pose;
  if (t >= t1) return keys_.back().pose;
  const auto next = std::upper_bound(keys_.begin(), keys_.end(), t,
                                     [](double x, const Keyframe& k) { return x < k.time; });
  const std::size_t i = static_cast<std::size_t>(next - keys_.begin()) - 1;
  const Keyframe& a = keys_[i];
  const Keyframe& b = keys_[i + 1];
  const float u = static_cast<float>((t - a.time) / (b.time - a.time));
  Pose p = interpolate(a.pose, b.pose, u);
  if (interpolation_ == Interpolation::Smooth) {
    // Catmull-Rom through the neighbours (ends repeated), which passes through every keyframe.
    const Eigen::Vector3f& p0 = keys_[i == 0 ? 0 : i - 1].pose.position;
    const Eigen::Vector3f& p1 = a.pose.position;
    const Eigen::Vector3f& p2 = b.pose.position;
    const Eigen::Vector3f& p3 = keys_[std::min(i + 2, keys_.size() - 1)].pose.position;
    const float u2 = u * u, u3 = u2 * u;
    p.position = 0.5f * ((2.0f * p1) + (-p0 + p2) * u + (2.0f * p0 - 5.0f * p1 + 4.0f * p2 - p3) * u2 +
                         (-p0 + 3.0f * p1 - 3.0f * p2 + p3) * u3);
  }
  return p;
}

TrackingSample PathSource::poll(double now) { return {at(now), now, std::nullopt, 0.0}; }

std::string PathSource::description() const { return description_; }

// --- replay ----------------------------------------------------------------------------------------

ReplaySource::ReplaySource(std::vector<Record> records, std::string name)
    : records_(std::move(records)), name_(std::move(name)) {}

std::unique_ptr<ReplaySource> ReplaySource::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open the tracking log");
  std::string line;
  int n = 0;
  std::vector<Record> records;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (n == 1) {
      if (line != kLogHeader)
        throw ConfigError(path, "line 1", std::string("not a tracking log; expected \"") + kLogHeader + "\"");
      continue;
    }
    if (n == 2) {
      if (line != kLogColumns) throw ConfigError(path, "line 2", std::string("expected the columns ") + kLogColumns);
      continue;
    }
    if (line.empty()) continue;
    const auto f = splitCsv(line);
    if (static_cast<int>(f.size()) != kLogFields)
      throw ConfigError(path, "line " + std::to_string(n),
                        "expected " + std::to_string(kLogFields) + " columns, got " + std::to_string(f.size()));
    Record r;
    r.time = csvNumber(f[0], path, n, "time");
    if (!records.empty() && r.time < records.back().time)
      throw ConfigError(path, "line " + std::to_string(n), "times must not decrease");
    if (!allEmpty(f, 1, 8)) {
      r.sample.headTime = csvNumber(f[1], path, n, "head_time");
      r.sample.head = parsePose(f, 2, path, n);
    }
    if (!allEmpty(f, 9, 11)) {
      r.sample.wandTime = csvNumber(f[9], path, n, "wand_time");
      WandState w;
      w.pose = parsePose(f, 10, path, n);
      const double buttons = csvNumber(f[17], path, n, "buttons");
      if (buttons < 0 || buttons > 4294967295.0 || buttons != std::floor(buttons))
        throw ConfigError(path, "line " + std::to_string(n), "buttons: expected a 32-bit mask");
      w.buttons = static_cast<std::uint32_t>(buttons);
      w.joystick = Eigen::Vector2d(csvNumber(f[18], path, n, "joystick_x"), csvNumber(f[19], path, n, "joystick_y"))
                       .cast<float>();
      r.sample.wand = w;
    }
    records.push_back(std::move(r));
  }
  if (n < 2) throw ConfigError(path, "", "not a tracking log (empty)");
  return std::make_unique<ReplaySource>(std::move(records), path);
}

TrackingSample ReplaySource::poll(double now) {
  const auto next = std::upper_bound(records_.begin(), records_.end(), now,
                                     [](double x, const Record& r) { return x < r.time; });
  if (next == records_.begin()) return {};
  return std::prev(next)->sample;
}

std::string ReplaySource::description() const {
  std::ostringstream s;
  s << "replay of " << name_ << " (" << records_.size() << " records"
    << (records_.empty() ? "" : ", " + std::to_string(records_.back().time) + " s") << ")";
  return s.str();
}

// --- recorder --------------------------------------------------------------------------------------

RecordingSource::RecordingSource(std::unique_ptr<TrackingSource> source, const std::string& logPath)
    : source_(std::move(source)), path_(logPath), log_(logPath) {
  if (!log_) throw std::runtime_error("cannot write the tracking log " + logPath);
  log_ << kLogHeader << '\n' << kLogColumns << '\n';
}

RecordingSource::~RecordingSource() { log_.flush(); }

TrackingSample RecordingSource::poll(double now) {
  const TrackingSample s = source_->poll(now);
  log_ << std::setprecision(17) << now << ',';
  if (s.head)
    log_ << s.headTime << ',' << formatPose(*s.head);
  else
    log_ << ",,,,,,,";
  log_ << ',';
  if (s.wand)
    log_ << s.wandTime << ',' << formatPose(s.wand->pose) << ',' << s.wand->buttons << ',' << s.wand->joystick.x()
         << ',' << s.wand->joystick.y();
  else
    log_ << ",,,,,,,,,,";
  log_ << '\n';
  if (!log_) throw std::runtime_error("writing the tracking log " + path_ + " failed");
  return s;
}

std::string RecordingSource::description() const { return source_->description() + ", recorded to " + path_; }

// --- guard -----------------------------------------------------------------------------------------

HeadGuard::HeadGuard(double holdSeconds, Pose fallback, std::function<void(const std::string&)> warn)
    : hold_(holdSeconds), fallback_(fallback), warn_(std::move(warn)) {}

const char* HeadGuard::stateName(State state) {
  switch (state) {
    case State::Tracked:
      return "tracked";
    case State::Held:
      return "held";
    case State::Fallback:
      return "fallback";
  }
  return "?";
}

Pose HeadGuard::head(const TrackingSample& sample, double now) {
  const double age = sample.head ? now - sample.headTime : 1e300;
  State next;
  if (sample.head && age <= std::min(hold_, 0.1))
    next = State::Tracked;
  else if (sample.head && age <= hold_)
    next = State::Held;
  else
    next = State::Fallback;
  if (next == State::Fallback && state_ != State::Fallback && warn_) {
    std::ostringstream s;
    if (sample.head)
      s << "tracking: no head pose for " << std::setprecision(3) << age << " s (hold " << hold_
        << " s); using the default head pose";
    else
      s << "tracking: no head pose " << (everTracked_ ? "any more" : "yet") << "; using the default head pose";
    warn_(s.str());
  }
  if (next != State::Fallback && state_ == State::Fallback && everTracked_ && warn_)
    warn_("tracking: head pose back");
  state_ = next;
  if (next == State::Fallback) return fallback_;
  everTracked_ = true;
  return *sample.head;
}

// --- specifications --------------------------------------------------------------------------------

TrackingSetup openTracking(const std::string& spec) {
  TrackingSetup setup;
  auto numbers = [&](const std::string& list) {
    std::vector<double> v;
    std::istringstream in(list);
    std::string item;
    while (std::getline(in, item, ',')) {
      char* end = nullptr;
      const double x = std::strtod(item.c_str(), &end);
      if (item.empty() || *end || !std::isfinite(x))
        throw ConfigError("--tracking " + spec, "", "expected numbers separated by commas, got \"" + item + "\"");
      v.push_back(x);
    }
    return v;
  };
  if (spec.empty() || spec == "fixed") {
    setup.source = std::make_unique<FixedSource>(defaultHeadPose());
    return setup;
  }
  if (spec.rfind("fixed:", 0) == 0) {
    const auto v = numbers(spec.substr(6));
    if (v.size() != 3 && v.size() != 4)
      throw ConfigError("--tracking " + spec, "", "expected fixed:X,Y,Z or fixed:X,Y,Z,YAW (metres, degrees)");
    Pose p;
    p.position = Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
    p.orientation = yawPitchRoll(v.size() == 4 ? static_cast<float>(v[3]) : 0.0f, 0.0f, 0.0f);
    setup.source = std::make_unique<FixedSource>(p);
    return setup;
  }
  if (spec == "dtrack" || spec.rfind("dtrack:", 0) == 0) {
    DTrackSettings s;
    if (spec.size() > 7) {
      const auto v = numbers(spec.substr(7));
      if (v.size() != 1 || v[0] < 1 || v[0] > 65535 || v[0] != std::floor(v[0]))
        throw ConfigError("--tracking " + spec, "", "expected dtrack:PORT with a port from 1 to 65535");
      s.port = static_cast<int>(v[0]);
    }
    setup.source = std::make_unique<DTrackSource>(s);
    return setup;
  }
  if (spec.rfind("replay:", 0) == 0) {
    setup.source = ReplaySource::load(spec.substr(7));
    return setup;
  }
  const std::string ext = std::filesystem::path(spec).extension().string();
  if (ext == ".csv") {
    std::ifstream in(spec);
    std::string first;
    std::getline(in, first);
    if (first.rfind(kLogHeader, 0) == 0)
      setup.source = ReplaySource::load(spec);
    else
      setup.source = PathSource::load(spec);
    return setup;
  }
  if (ext != ".json")
    throw ConfigError("--tracking " + spec, "",
                      "expected fixed, fixed:X,Y,Z[,YAW], dtrack[:PORT], replay:LOG.csv, or a .json or .csv file");
  const json root = detail::readJsonFile(spec);
  const JsonObject o(root, "", spec,
                     {"version", "type", "hold_seconds", "fallback", "interpolation", "loop", "keyframes", "log",
                      "position", "yaw_pitch_roll", "bind", "port", "head_body", "flystick", "room_up",
                      "max_packet_bytes"});
  o.integer("version", 1, 1);
  const std::string type = o.word("type", {"fixed", "path", "replay", "dtrack"}, std::string("path"));
  setup.holdSeconds = o.number("hold_seconds", 0.0, 3600.0, 0.5);
  if (o.has("fallback")) setup.fallback = readPoseJson(o.object("fallback", {"position", "yaw_pitch_roll"}));
  auto only = [&](std::initializer_list<const char*> keys) {
    for (const char* k : keys)
      if (o.has(k)) o.fail(o.at(k), "not used by a tracking source of type \"" + type + "\"");
  };
  if (type == "fixed") {
    only({"interpolation", "loop", "keyframes", "log", "bind", "port", "head_body", "flystick", "room_up", "max_packet_bytes"});
    Pose p = defaultHeadPose();
    if (o.has("position")) p = readPoseJson(o);
    setup.source = std::make_unique<FixedSource>(p);
  } else if (type == "path") {
    only({"log", "position", "yaw_pitch_roll", "bind", "port", "head_body", "flystick", "room_up", "max_packet_bytes"});
    const auto interp = o.word("interpolation", {"linear", "smooth"}, std::string("smooth"));
    setup.source = std::make_unique<PathSource>(
        keyframesFromJson(o), interp == "smooth" ? PathSource::Interpolation::Smooth : PathSource::Interpolation::Linear,
        o.boolean("loop", false));
  } else if (type == "replay") {
    only({"interpolation", "loop", "keyframes", "position", "yaw_pitch_roll", "bind", "port", "head_body", "flystick",
          "room_up", "max_packet_bytes"});
    const auto base = std::filesystem::path(spec).parent_path();
    setup.source = ReplaySource::load((base / o.text("log")).string());
  } else {
    only({"interpolation", "loop", "keyframes", "log", "position", "yaw_pitch_roll"});
    DTrackSettings s;
    s.bind = o.text("bind", s.bind);
    s.port = o.integer("port", 0, 65535, s.port);
    s.headBody = o.integer("head_body", 0, 1000000, s.headBody);
    s.flystick = o.integer("flystick", 0, 1000000, s.flystick);
    s.roomUp = o.word("room_up", {"y", "z"}, std::string("z")) == "z" ? DTrackSettings::RoomUp::Z : DTrackSettings::RoomUp::Y;
    s.maxPacketBytes = static_cast<std::size_t>(o.integer("max_packet_bytes", 256, 65507, static_cast<int>(s.maxPacketBytes)));
    setup.source = std::make_unique<DTrackSource>(s);
  }
  return setup;
}

}  // namespace mpscave::vr
