// ART DTrack UDP packets: whatever arrives on the port is parsed or refused, never trusted.
#include <string_view>

#include "FuzzSupport.hpp"
#include "mpscave/vr/DTrack.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)mpscave::vr::parseDTrack(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
