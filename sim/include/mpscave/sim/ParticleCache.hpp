#pragma once
// A particle cache: the frames of a baked run in one file, each compressed (zlib) and checked (CRC-32),
// for scenes a machine cannot simulate live (`mpscave bake`, `mpscave play`). Frames are appended as they
// are made, so an interrupted bake keeps every frame written; a reader reports a truncated or damaged
// file and still gives the frames before the damage.
//
// Layout (little-endian): "MPSCACHE", u32 version (2), u32 header bytes, header JSON, the first frame's
// particle types; then per frame "FRME", u32 index, f64 time, i64 step, u32 raw bytes, u32 packed bytes,
// u32 CRC-32 of the packed bytes, packed bytes (zlib of float32 positions [3N], velocities [3N], pressure
// [N], u8 types [N]; N may change from frame to frame; version 1 had no types and one N), u32 extra bytes, extra
// (a blob the caller stores with the frame, e.g. a surface mesh; zlib, CRC-32 covered by the frame's).

#include <cstdint>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "mpscave/sim/Snapshot.hpp"

namespace mpscave::sim {

struct CacheHeader {
  int dimension = 2;
  double l0 = 0.0;
  std::vector<ParticleType> types;  ///< per particle at the start (frames carry their own)
  std::string metadata = "{}";      ///< JSON the caller keeps with the cache (scene, viewer, surface settings)
};

class ParticleCacheWriter {
 public:
  /// Creates (truncates) the file and writes the header. Throws std::runtime_error naming the file.
  ParticleCacheWriter(const std::string& path, const CacheHeader& header);
  /// Appends one frame (the snapshot's particles, their number may change) and an optional blob, flushed.
  void add(const Snapshot& snapshot, const std::string& extra = {});
  std::size_t frames() const { return frames_; }
  std::uint64_t bytes() const { return bytes_; }
  std::uint64_t rawBytes() const { return raw_; }

 private:
  std::string path_;
  std::ofstream out_;
  std::size_t particles_ = 0, frames_ = 0;
  std::uint64_t bytes_ = 0, raw_ = 0;
};

struct CacheFrame {
  Snapshot snapshot;
  std::string extra;
};

class ParticleCacheReader {
 public:
  /// Reads the header and indexes the frames. A file that is not a cache throws InputError; a truncated or
  /// damaged frame ends the index there and is described by problem().
  explicit ParticleCacheReader(const std::string& path);
  const CacheHeader& header() const { return header_; }
  std::size_t frames() const { return index_.size(); }
  double time(std::size_t frame) const { return index_[frame].time; }
  /// Decompresses one frame (fields: pressure; velocities set). Throws InputError if it fails to inflate.
  CacheFrame read(std::size_t frame) const;
  /// Empty when the whole file is sound; else "truncated in frame 12 ..." or "frame 7 is damaged ...".
  const std::string& problem() const { return problem_; }

 private:
  struct Entry {
    double time;
    std::int64_t step;
    std::uint64_t offset;  ///< of the packed bytes
    std::uint32_t raw, packed, extra;
  };
  std::string path_;
  CacheHeader header_;
  std::vector<Entry> index_;
  std::string problem_;
  std::uint32_t version_ = 0;
};

}  // namespace mpscave::sim
