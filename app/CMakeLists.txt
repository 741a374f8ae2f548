# The mpscave binary: command line, scene loading, run loop, progress display.
add_executable(mpscave main.cpp SimulateCommand.cpp SurfaceCommand.cpp RenderCommand.cpp VrCommands.cpp CacheCommands.cpp RunCommand.cpp SceneGeometry.cpp Progress.cpp Interrupt.cpp DoctorCommand.cpp)
# The version header (mpscave --version, doctor): the commit at every build, not at configure time.
set(version_header ${CMAKE_CURRENT_BINARY_DIR}/generated/MpscaveVersion.hpp)
add_custom_target(mpscave_version
  COMMAND ${CMAKE_COMMAND} -DOUT=${version_header} -DSOURCE=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DBUILD_TYPE=${CMAKE_BUILD_TYPE} -P ${PROJECT_SOURCE_DIR}/cmake/WriteVersion.cmake
  BYPRODUCTS ${version_header}
  COMMENT "mpscave version header")
add_dependencies(mpscave mpscave_version)
target_include_directories(mpscave PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(mpscave PRIVATE mpscave_sim mpscave_render mpscave_vr mpscave_vr_openxr mpscave_warnings CLI11::CLI11 TBB::tbb nlohmann_json::nlohmann_json)
