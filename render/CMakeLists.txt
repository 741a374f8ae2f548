# mpscave_render: surface reconstruction (render/surface, the only place that includes OpenVDB) and,
# later, the EGL renderer. Depends on sim's Snapshot type.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)

add_library(mpscave_render STATIC
  surface/BlockRasteriser.cpp
  surface/SurfaceReconstructor.cpp  # OpenVDB
  surface/OpenVdbReference.cpp      # OpenVDB
  src/TriangleMesh.cpp)
target_include_directories(mpscave_render PUBLIC include PRIVATE surface)
target_link_libraries(mpscave_render
  PUBLIC mpscave_sim Eigen3::Eigen
  PRIVATE mpscave_warnings TBB::tbb OpenVDB::openvdb)
