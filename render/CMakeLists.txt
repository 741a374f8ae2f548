# mpscave_render: surface reconstruction (render/surface, the only place that includes OpenVDB) and,
# later, the EGL renderer. Depends on sim's Snapshot type.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
find_package(PNG REQUIRED)
find_package(assimp REQUIRED)
find_package(glfw3 3.3 REQUIRED)
find_package(X11 REQUIRED)  # XFree and DisplayString for the GLX context

add_library(mpscave_render STATIC
  surface/BlockRasteriser.cpp
  surface/BlockMesher.cpp
  surface/SurfaceReconstructor.cpp  # OpenVDB
  surface/OpenVdbReference.cpp      # OpenVDB
  src/TriangleMesh.cpp
  src/Camera.cpp
  src/Image.cpp          # libpng
  src/EglContext.cpp     # EGL (through epoxy)
  src/Renderer.cpp       # GL (through epoxy)
  src/MeshImport.cpp     # assimp
  src/Window.cpp)        # GLFW (desktop windows)
target_include_directories(mpscave_render PUBLIC include PRIVATE surface)
target_link_libraries(mpscave_render
  PUBLIC mpscave_sim Eigen3::Eigen
  PRIVATE mpscave_warnings TBB::tbb OpenVDB::openvdb PkgConfig::EPOXY PNG::PNG assimp::assimp glfw X11::X11)
# Shaders are read at run time; the source tree's folder is the default (MPSCAVE_SHADERS overrides).
set_source_files_properties(src/Renderer.cpp PROPERTIES
  COMPILE_DEFINITIONS MPSCAVE_SHADER_DIR="${PROJECT_SOURCE_DIR}/shaders")
