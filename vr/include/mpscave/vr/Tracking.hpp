#pragma once
// Tracking sources: where the head (and the wand, or flystick) are, in tracker space. A source is polled
// just before a frame is drawn with the caller's clock (seconds since the run started: wall time when
// live, the frame's time off-screen). Sources: a fixed pose, a scripted path, the replay of a recorded
// log, ART DTrack over UDP (DTrack.hpp); any of them can be recorded.

#include <cstdint>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mpscave/vr/Pose.hpp"

namespace mpscave::vr {

struct WandState {
  Pose pose;
  std::uint32_t buttons = 0;  ///< bit i: button i pressed
  Eigen::Vector2f joystick = Eigen::Vector2f::Zero();  ///< x right, y forward, each -1..1
};

struct TrackingSample {
  std::optional<Pose> head;
  double headTime = 0.0;  ///< when the head pose was measured, on the caller's clock
  std::optional<WandState> wand;
  double wandTime = 0.0;
};

/// Packets or lines a source received and what it dropped (never a crash).
struct TrackingStats {
  std::uint64_t received = 0, used = 0;
  std::uint64_t garbage = 0, truncated = 0, oversized = 0, absurd = 0;
  std::string lastProblem;
  std::uint64_t dropped() const { return garbage + truncated + oversized + absurd; }
};

class TrackingSource {
 public:
  virtual ~TrackingSource() = default;
  virtual TrackingSample poll(double now) = 0;
  virtual std::string description() const = 0;
  virtual TrackingStats stats() const { return {}; }
};

class FixedSource final : public TrackingSource {
 public:
  explicit FixedSource(Pose head) : head_(head) {}
  TrackingSample poll(double now) override;
  std::string description() const override;

 private:
  Pose head_;
};

struct Keyframe {
  double time = 0.0;
  Pose pose;
};

/// A scripted head path: keyframes interpolated linearly or smoothly (Catmull-Rom positions, spherical
/// orientations), held at the ends or looped.
class PathSource final : public TrackingSource {
 public:
  enum class Interpolation { Linear, Smooth };
  PathSource(std::vector<Keyframe> keys, Interpolation interpolation, bool loop);
  /// JSON ({"version": 1, "keyframes": [{"time", "position", "yaw_pitch_roll"}], ...}) or CSV
  /// (time,x,y,z,yaw,pitch,roll with a header line). Throws ConfigError naming the file and place.
  static std::unique_ptr<PathSource> load(const std::string& path);
  TrackingSample poll(double now) override;
  std::string description() const override;
  Pose at(double time) const;
  double duration() const { return keys_.back().time - keys_.front().time; }

 private:
  std::vector<Keyframe> keys_;
  Interpolation interpolation_;
  bool loop_;
  std::string description_;
};

/// Plays back a log written by RecordingSource: at time t, the newest record at or before t.
class ReplaySource final : public TrackingSource {
 public:
  struct Record {
    double time = 0.0;
    TrackingSample sample;
  };
  explicit ReplaySource(std::vector<Record> records, std::string name);
  /// Throws ConfigError naming the file and the line.
  static std::unique_ptr<ReplaySource> load(const std::string& path);
  TrackingSample poll(double now) override;
  std::string description() const override;
  const std::vector<Record>& records() const { return records_; }

 private:
  std::vector<Record> records_;
  std::string name_;
};

/// Writes every sample of the source it wraps to a log (CSV) that ReplaySource reads back.
class RecordingSource final : public TrackingSource {
 public:
  RecordingSource(std::unique_ptr<TrackingSource> source, const std::string& logPath);
  ~RecordingSource() override;
  TrackingSample poll(double now) override;
  std::string description() const override;
  TrackingStats stats() const override { return source_->stats(); }

 private:
  std::unique_ptr<TrackingSource> source_;
  std::string path_;
  std::ofstream log_;
};

/// The head pose to draw with: the source's newest pose while it is fresh, held for `holdSeconds` when
/// the source goes silent, then the fallback pose (the default head) with one warning, until the source
/// speaks again.
class HeadGuard {
 public:
  enum class State { Tracked, Held, Fallback };
  HeadGuard(double holdSeconds, Pose fallback, std::function<void(const std::string&)> warn = {});
  Pose head(const TrackingSample& sample, double now);
  State state() const { return state_; }
  static const char* stateName(State state);  ///< "tracked", "held", "fallback"

 private:
  double hold_;
  Pose fallback_;
  std::function<void(const std::string&)> warn_;
  State state_ = State::Tracked;
  bool everTracked_ = false;
};

/// A source with its guard settings, as a tracking specification names it.
struct TrackingSetup {
  std::unique_ptr<TrackingSource> source;
  double holdSeconds = 0.5;
  Pose fallback = defaultHeadPose();
};

/// Opens a tracking source from a specification:
///   "fixed" (the default head), "fixed:X,Y,Z[,YAW]" (metres, degrees),
///   "dtrack" or "dtrack:PORT" (UDP on 127.0.0.1),
///   "replay:LOG.csv", a path file (.json or .csv keyframes), or a tracking file (.json with "type":
///   "fixed", "path", "replay" or "dtrack" and the guard's "hold_seconds" and "fallback").
/// Throws ConfigError for bad specifications and files.
TrackingSetup openTracking(const std::string& spec);

}  // namespace mpscave::vr
