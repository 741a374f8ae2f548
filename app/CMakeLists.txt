# The mpscave binary: command line, scene loading, run loop, progress display.
add_executable(mpscave main.cpp SimulateCommand.cpp SurfaceCommand.cpp RenderCommand.cpp VrCommands.cpp CacheCommands.cpp RunCommand.cpp SceneGeometry.cpp Progress.cpp Interrupt.cpp)
target_link_libraries(mpscave PRIVATE mpscave_sim mpscave_render mpscave_vr mpscave_vr_openxr mpscave_warnings CLI11::CLI11 TBB::tbb nlohmann_json::nlohmann_json)
