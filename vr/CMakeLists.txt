# mpscave_vr: display configurations (CAVE walls, HMD eyes, desktop), the one projection path, stereo
# output, navigation and tracking sources (fixed, scripted, replay, ART DTrack over UDP). No GL, no MPS:
# it hands the renderer views (render/View.hpp) and takes back images.
add_library(mpscave_vr STATIC
  src/Pose.cpp
  src/Projection.cpp
  src/Display.cpp
  src/Xml.cpp            # the part of XML that ParaView's .pvx files use
  src/JsonReader.cpp
  src/Offscreen.cpp
  src/Navigation.cpp
  src/Tracking.cpp
  src/DTrack.cpp)        # POSIX UDP socket
target_include_directories(mpscave_vr PUBLIC include PRIVATE src)
target_link_libraries(mpscave_vr
  PUBLIC mpscave_render Eigen3::Eigen
  PRIVATE mpscave_warnings nlohmann_json::nlohmann_json)
