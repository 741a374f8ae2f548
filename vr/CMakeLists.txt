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

# Live HMDs through OpenXR (Debian's libopenxr-dev: the Khronos loader). The only target that includes
# OpenXR headers; it hands the runtime the renderer's EGL context (XR_MNDX_egl_enable).
find_package(OpenXR REQUIRED CONFIG)
add_library(mpscave_vr_openxr STATIC openxr/OpenXrSession.cpp)
target_link_libraries(mpscave_vr_openxr
  PUBLIC mpscave_vr
  PRIVATE mpscave_warnings OpenXR::openxr_loader OpenXR::headers)
target_compile_definitions(mpscave_vr_openxr INTERFACE MPSCAVE_HAVE_OPENXR=1)
# OpenXR's structures are filled as `XrFoo info{XR_TYPE_FOO};` (the rest zero), as its specification does.
target_compile_options(mpscave_vr_openxr PRIVATE -Wno-missing-field-initializers)
