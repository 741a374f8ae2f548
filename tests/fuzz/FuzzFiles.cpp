// The loaders that read a path: particle snapshots (.vtu), particle caches, PLY meshes, scripted head paths
// (JSON or CSV) and recorded tracking logs. The first byte picks the loader; the rest is the file.
#include "FuzzSupport.hpp"
#include "mpscave/render/TriangleMesh.hpp"
#include "mpscave/sim/Errors.hpp"
#include "mpscave/sim/ParticleCache.hpp"
#include "mpscave/sim/ParticleOutput.hpp"
#include "mpscave/vr/Errors.hpp"
#include "mpscave/vr/Tracking.hpp"

using namespace mpscave;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t* file = data + 1;
  const std::size_t bytes = size - 1;
  try {
    switch (data[0] % 6) {
      case 0:
        (void)sim::readVtu(fuzz::asFile(file, bytes, ".vtu"));
        break;
      case 1: {
        const sim::ParticleCacheReader cache(fuzz::asFile(file, bytes, ".mpscache"));
        for (std::size_t k = 0; k < cache.frames(); ++k) (void)cache.read(k);
        break;
      }
      case 2:
        try {
          (void)render::readPly(fuzz::asFile(file, bytes, ".ply"));
        } catch (const std::runtime_error&) {  // readPly's refusals name the file in a runtime_error
        }
        break;
      case 3:
        (void)vr::PathSource::load(fuzz::asFile(file, bytes, ".json"))->at(0.5);
        break;
      case 4:
        (void)vr::PathSource::load(fuzz::asFile(file, bytes, ".csv"))->at(0.5);
        break;
      case 5:
        (void)vr::ReplaySource::load(fuzz::asFile(file, bytes, ".csv"));
        break;
    }
  } catch (const sim::InputError&) {
  } catch (const vr::ConfigError&) {
  }
  return 0;
}
