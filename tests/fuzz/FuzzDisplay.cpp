// Display files, JSON or ParaView .pvx (input starting with '<'), and the views they give a head at the
// tracker origin.
#include "FuzzSupport.hpp"
#include "mpscave/vr/Display.hpp"
#include "mpscave/vr/Errors.hpp"
#include "mpscave/vr/Pose.hpp"

using namespace mpscave::vr;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = mpscave::fuzz::text(data, size);
  try {
    const Display d =
        size > 0 && data[0] == '<' ? parsePvx(text, "fuzz.pvx") : parseDisplayJson(text, "fuzz.json");
    (void)displayViews(d, Pose{});
  } catch (const ConfigError&) {
  }
  return 0;
}
