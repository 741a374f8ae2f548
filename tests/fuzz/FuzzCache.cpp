// Particle caches past their CRCs: the Files target's mutations almost never keep a frame's CRC-32 right,
// so the inflating and unpacking of frames stays unreached there. This target mends each frame before the
// reader sees it. The first byte chooses how: bit 0 set, the bytes where a frame's packed data sits are
// taken as its raw data and deflated (and so are the frame's extra bytes), bit 1 set, the frame keeps
// the raw sizes the input claims instead of the true ones; either way the CRC is then made right. The
// frames that decode are meshed (small ones), as `mpscave play` does with a cache without surfaces.
#include <zlib.h>

#include <cstring>
#include <string>

#include "FuzzSupport.hpp"
#include "mpscave/render/Surface.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/ParticleCache.hpp"

using namespace mpscave;

namespace {

constexpr std::size_t kFrameHeaderBytes = 36;  // "FRME", index, time, step, raw, packed, CRC

std::uint32_t u32(const std::string& s, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}
void setU32(std::string& s, std::size_t at, std::uint32_t v) {
  std::memcpy(s.data() + at, &v, 4);
}

std::string deflated(const std::string& raw) {
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string out(size, '\0');
  compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(raw.data()),
            static_cast<uLong>(raw.size()), 1);
  out.resize(size);
  return out;
}

/// The cache with every whole frame's CRC (and, when asked, its packing) made right; frames are
/// found as the reader finds them, from the header's JSON size and particle count (taken on trust: a wrong
/// count only moves where the frames seem to start).
std::string mend(const std::string& in, bool pack, bool keepClaimedSizes) {
  if (in.size() < 16) return in;
  std::size_t at = 16 + std::size_t{u32(in, 12)};
  if (at > in.size()) return in;
  // The particle count: the digits after "particles": in the header's JSON, if any.
  const std::string json = in.substr(16, at - 16);
  const std::size_t key = json.find("\"particles\":");
  if (key != std::string::npos) at += std::strtoull(json.c_str() + key + 12, nullptr, 10) % (in.size() + 1);
  if (at > in.size()) return in;
  std::string out = in.substr(0, at);
  while (at + kFrameHeaderBytes + 8 <= in.size()) {
    std::string head = in.substr(at, kFrameHeaderBytes);
    const std::size_t packedBytes =
        std::min<std::size_t>(u32(head, 28), in.size() - at - kFrameHeaderBytes - 8);
    std::string packed = in.substr(at + kFrameHeaderBytes, packedBytes);
    std::string tail = in.substr(at + kFrameHeaderBytes + packedBytes, 8);
    const std::size_t blobAt = at + kFrameHeaderBytes + packedBytes + 8;
    const std::size_t blobBytes = std::min<std::size_t>(u32(tail, 0), in.size() - blobAt);
    std::string blob = in.substr(blobAt, blobBytes);
    at = blobAt + blobBytes;
    if (pack) {
      if (!keepClaimedSizes) {
        setU32(head, 24, static_cast<std::uint32_t>(packed.size()));
        setU32(tail, 4, static_cast<std::uint32_t>(blob.size()));
      }
      packed = deflated(packed);
      if (!blob.empty()) blob = deflated(blob);
    }
    setU32(head, 28, static_cast<std::uint32_t>(packed.size()));
    setU32(tail, 0, static_cast<std::uint32_t>(blob.size()));
    uLong c = crc32(0L, Z_NULL, 0);
    c = crc32(c, reinterpret_cast<const Bytef*>(packed.data()), static_cast<uInt>(packed.size()));
    c = crc32(c, reinterpret_cast<const Bytef*>(blob.data()), static_cast<uInt>(blob.size()));
    setU32(head, 32, static_cast<std::uint32_t>(c));
    out += head + packed + tail + blob;
  }
  return out + in.substr(at);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string file = mend(fuzz::text(data + 1, size - 1), data[0] & 1, data[0] & 2);
  try {
    const sim::ParticleCacheReader cache(
        fuzz::asFile(reinterpret_cast<const std::uint8_t*>(file.data()), file.size(), ".mpscache"));
    render::SurfaceReconstructor surface(render::SurfaceSettings{});
    for (std::size_t k = 0; k < cache.frames(); ++k) {
      const sim::CacheFrame frame = cache.read(k);
      if (frame.snapshot.size() <= 64) {
        try {
          (void)surface.reconstruct(frame.snapshot);
        } catch (const render::SurfaceInputError&) {
        }
      }
    }
  } catch (const sim::InputError&) {
  }
  return 0;
}
