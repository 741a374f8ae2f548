#include "mpscave/sim/ParticleCache.hpp"

#include <zlib.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "mpscave/sim/Errors.hpp"

namespace mpscave::sim {

namespace {

constexpr char kMagic[8] = {'M', 'P', 'S', 'C', 'A', 'C', 'H', 'E'};
constexpr char kFrameTag[4] = {'F', 'R', 'M', 'E'};
constexpr std::uint32_t kVersion = 2;
constexpr std::size_t kFrameBytesPerParticle = 7 * sizeof(float) + 1;  ///< version 2: floats and the type
constexpr std::size_t kFrameHeaderBytes = 4 + 4 + 8 + 8 + 4 + 4 + 4;

/// Whether zlib can pack `raw` bytes into `packed` ones: at most 1032 into one (its longest runs), and a
/// stream's header and checksum. A frame claiming more is damaged (and its claim would be allocated).
bool packable(std::uint64_t raw, std::uint64_t packed) {
  return raw <= 1032 * packed + 64;
}

template <class T>
void put(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}

template <class T>
T get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

std::string deflate(const std::string& raw) {
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string out(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw std::runtime_error("zlib compress2 failed");
  out.resize(size);
  return out;
}

bool inflate(const std::string& packed, std::size_t rawBytes, std::string& out) {
  out.assign(rawBytes, '\0');
  uLongf size = static_cast<uLongf>(rawBytes);
  return uncompress(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(packed.data()),
                    static_cast<uLong>(packed.size())) == Z_OK &&
         size == rawBytes;
}

std::uint32_t crc(const std::string& a, const std::string& b) {
  uLong c = crc32(0L, Z_NULL, 0);
  c = crc32(c, reinterpret_cast<const Bytef*>(a.data()), static_cast<uInt>(a.size()));
  c = crc32(c, reinterpret_cast<const Bytef*>(b.data()), static_cast<uInt>(b.size()));
  return static_cast<std::uint32_t>(c);
}

}  // namespace

ParticleCacheWriter::ParticleCacheWriter(const std::string& path, const CacheHeader& header)
    : path_(path), out_(path, std::ios::binary | std::ios::trunc), particles_(header.types.size()) {
  if (!out_) throw std::runtime_error("cannot write the cache " + path + ": " + std::strerror(errno));
  std::string h(kMagic, sizeof kMagic);
  const std::string json = nlohmann::json{{"dimension", header.dimension},
                                          {"l0", header.l0},
                                          {"particles", particles_},
                                          {"metadata", nlohmann::json::parse(header.metadata)}}
                               .dump();
  put<std::uint32_t>(h, kVersion);
  put<std::uint32_t>(h, static_cast<std::uint32_t>(json.size()));
  h += json;
  for (const ParticleType t : header.types) h.push_back(static_cast<char>(t));
  out_.write(h.data(), static_cast<std::streamsize>(h.size()));
  out_.flush();
  if (!out_) throw std::runtime_error("writing the cache " + path + " failed");
  bytes_ = h.size();
}

void ParticleCacheWriter::add(const Snapshot& s, const std::string& extra) {
  // Version 2: the particle count may change from frame to frame (inflows, outflows); each frame keeps
  // its types after the floats.
  const std::size_t n = s.size();
  std::string raw;
  raw.reserve(n * kFrameBytesPerParticle);
  for (const auto& p : s.positions) raw.append(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
  for (const auto& v : s.velocities) raw.append(reinterpret_cast<const char*>(v.data()), 3 * sizeof(float));
  const auto it = s.fields.find("pressure");
  const std::vector<float> zeros(n, 0.0f);
  const std::vector<float>& p = it != s.fields.end() ? it->second : zeros;
  raw.append(reinterpret_cast<const char*>(p.data()), n * sizeof(float));
  for (const ParticleType t : s.types) raw.push_back(static_cast<char>(t));
  const std::string packed = deflate(raw);
  const std::string blob = extra.empty() ? std::string() : deflate(extra);
  std::string h(kFrameTag, 4);
  put<std::uint32_t>(h, static_cast<std::uint32_t>(frames_));
  put<double>(h, s.time);
  put<std::int64_t>(h, s.step);
  put<std::uint32_t>(h, static_cast<std::uint32_t>(raw.size()));
  put<std::uint32_t>(h, static_cast<std::uint32_t>(packed.size()));
  put<std::uint32_t>(h, crc(packed, blob));
  std::string tail;
  put<std::uint32_t>(tail, static_cast<std::uint32_t>(blob.size()));
  put<std::uint32_t>(tail, static_cast<std::uint32_t>(extra.size()));
  out_.write(h.data(), static_cast<std::streamsize>(h.size()));
  out_.write(packed.data(), static_cast<std::streamsize>(packed.size()));
  out_.write(tail.data(), static_cast<std::streamsize>(tail.size()));
  out_.write(blob.data(), static_cast<std::streamsize>(blob.size()));
  out_.flush();
  if (!out_) throw std::runtime_error("writing the cache " + path_ + " failed");
  ++frames_;
  bytes_ += h.size() + packed.size() + tail.size() + blob.size();
  raw_ += raw.size() + extra.size();
}

ParticleCacheReader::ParticleCacheReader(const std::string& path) : path_(path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(path, "", "cannot open the cache");
  const std::uint64_t fileSize = static_cast<std::uint64_t>(in.tellg());
  // Reads `n` bytes at `at` into `out`; false when the file ends first. One frame in memory at a time.
  auto readAt = [&](std::uint64_t at, std::uint64_t n, std::string& out) {
    if (n > fileSize || at > fileSize - n) return false;  // (at + n could wrap around)
    out.resize(n);
    in.seekg(static_cast<std::streamoff>(at));
    in.read(out.data(), static_cast<std::streamsize>(n));
    return static_cast<bool>(in);
  };
  std::string head;
  if (!readAt(0, 16, head) || std::memcmp(head.data(), kMagic, 8) != 0)
    throw InputError(path, "", "not an mpscave particle cache (no MPSCACHE header)");
  version_ = get<std::uint32_t>(head.data() + 8);
  if (version_ != 1 && version_ != kVersion)
    throw InputError(path, "", "cache version " + std::to_string(version_) + "; this mpscave reads versions 1 and 2");
  const std::uint32_t jsonBytes = get<std::uint32_t>(head.data() + 12);
  std::string text;
  if (!readAt(16, jsonBytes, text)) throw InputError(path, "", "truncated in its header");
  std::size_t particles = 0;
  try {
    const auto json = nlohmann::json::parse(text);
    header_.dimension = json.at("dimension").get<int>();
    header_.l0 = json.at("l0").get<double>();
    particles = json.at("particles").get<std::size_t>();
    header_.metadata = json.value("metadata", nlohmann::json::object()).dump();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, "", std::string("damaged header: ") + e.what());
  }
  if (header_.dimension != 2 && header_.dimension != 3)
    throw InputError(path, "",
                     "damaged header: dimension " + std::to_string(header_.dimension) + ", not 2 or 3");
  if (!(header_.l0 > 0.0) || !std::isfinite(header_.l0))
    throw InputError(path, "", "damaged header: l0 " + std::to_string(header_.l0) + ", not a length");
  std::uint64_t at = 16 + jsonBytes;
  if (!readAt(at, particles, text)) throw InputError(path, "", "truncated in its particle types");
  header_.types.resize(particles);
  for (std::size_t i = 0; i < particles; ++i) {
    const auto t = static_cast<unsigned char>(text[i]);
    if (t > 2) throw InputError(path, "", "damaged particle types in the header");
    header_.types[i] = static_cast<ParticleType>(t);
  }
  at += particles;
  // Frames: stop at the first that is cut off or does not check out.
  std::string frameHead, packed, tail, blob;
  while (at < fileSize) {
    const std::size_t k = index_.size();
    const std::string where = " (byte " + std::to_string(at) + " of " + std::to_string(fileSize) + ")";
    if (!readAt(at, kFrameHeaderBytes, frameHead)) {
      problem_ = "truncated in frame " + std::to_string(k) + where;
      break;
    }
    if (std::memcmp(frameHead.data(), kFrameTag, 4) != 0 || get<std::uint32_t>(frameHead.data() + 4) != k) {
      problem_ = "frame " + std::to_string(k) + " is damaged: no frame header" + where;
      break;
    }
    Entry e;
    e.time = get<double>(frameHead.data() + 8);
    e.step = get<std::int64_t>(frameHead.data() + 16);
    e.raw = get<std::uint32_t>(frameHead.data() + 24);
    e.packed = get<std::uint32_t>(frameHead.data() + 28);
    const std::uint32_t check = get<std::uint32_t>(frameHead.data() + 32);
    e.offset = at + kFrameHeaderBytes;
    if ((version_ == 1 ? e.raw != particles * 7 * sizeof(float) : e.raw % kFrameBytesPerParticle != 0) ||
        !packable(e.raw, e.packed)) {
      problem_ = "frame " + std::to_string(k) + " is damaged: wrong size" + where;
      break;
    }
    if (!readAt(e.offset, e.packed, packed) || !readAt(e.offset + e.packed, 8, tail)) {
      problem_ = "truncated in frame " + std::to_string(k) + where;
      break;
    }
    const std::uint32_t blobBytes = get<std::uint32_t>(tail.data());
    e.extra = get<std::uint32_t>(tail.data() + 4);
    if (!readAt(e.offset + e.packed + 8, blobBytes, blob)) {
      problem_ = "truncated in frame " + std::to_string(k) + where;
      break;
    }
    if (!packable(e.extra, blobBytes) || (blobBytes == 0) != (e.extra == 0)) {
      problem_ = "frame " + std::to_string(k) + " is damaged: wrong size of its extra data" + where;
      break;
    }
    if (crc(packed, blob) != check) {
      problem_ = "frame " + std::to_string(k) + " is damaged: CRC mismatch" + where;
      break;
    }
    if (!std::isfinite(e.time) || (!index_.empty() && !(e.time >= index_.back().time))) {
      problem_ = "frame " + std::to_string(k) + " is damaged: its time " +
                 (std::isfinite(e.time) ? "goes back" : "is not finite") + where;
      break;
    }
    index_.push_back(e);
    at = e.offset + e.packed + 8 + blobBytes;
  }
}

CacheFrame ParticleCacheReader::read(std::size_t frame) const {
  const Entry& e = index_.at(frame);
  std::ifstream in(path_, std::ios::binary);
  const std::uint32_t blobBytes = [&] {
    in.seekg(static_cast<std::streamoff>(e.offset + e.packed));
    char b[4];
    in.read(b, 4);
    return get<std::uint32_t>(b);
  }();
  std::string packed(e.packed, '\0'), blob(blobBytes, '\0'), raw, extra;
  in.seekg(static_cast<std::streamoff>(e.offset));
  in.read(packed.data(), e.packed);
  in.seekg(static_cast<std::streamoff>(e.offset + e.packed + 8));
  in.read(blob.data(), blobBytes);
  if (!in || !inflate(packed, e.raw, raw) || (blobBytes && !inflate(blob, e.extra, extra)))
    throw InputError(path_, "frame " + std::to_string(frame), "cannot be decompressed");
  CacheFrame f;
  Snapshot& s = f.snapshot;
  const std::size_t n = version_ == 1 ? header_.types.size() : e.raw / kFrameBytesPerParticle;
  s.dimension = header_.dimension;
  s.l0 = header_.l0;
  s.time = e.time;
  s.step = e.step;
  s.types = header_.types;
  if (version_ != 1) {
    s.types.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto t = static_cast<unsigned char>(raw[n * 7 * sizeof(float) + i]);
      if (t > 2) throw InputError(path_, "frame " + std::to_string(frame), "damaged particle types");
      s.types[i] = static_cast<ParticleType>(t);
    }
  }
  s.positions.resize(n);
  s.velocities.resize(n);
  const char* p = raw.data();
  for (std::size_t i = 0; i < n; ++i, p += 12) std::memcpy(s.positions[i].data(), p, 12);
  for (std::size_t i = 0; i < n; ++i, p += 12) std::memcpy(s.velocities[i].data(), p, 12);
  std::vector<float> pressure(n);
  std::memcpy(pressure.data(), p, n * sizeof(float));
  s.fields["pressure"] = std::move(pressure);
  f.extra = std::move(extra);
  return f;
}

}  // namespace mpscave::sim
