# mpscave_sim: the MPS simulation. No GL; third-party headers only in its .cpp files (Eigen excepted).
add_library(mpscave_sim STATIC
  src/Scene.cpp
  src/NeighbourGrid.cpp
  src/MpsSimulation.cpp
  src/ParticleSetup.cpp
  src/NeighbourPairs.cpp
  src/Prediction.cpp
  src/PressureStep.cpp
  src/PressureSolver.cpp
  src/CholmodSolver.cpp
  src/ParticleOutput.cpp
  src/Run.cpp
  src/Validation.cpp
  src/ParticleCache.cpp)  # zlib
target_include_directories(mpscave_sim PUBLIC include PRIVATE src)
target_link_libraries(mpscave_sim
  PUBLIC Eigen3::Eigen
  PRIVATE mpscave_warnings TBB::tbb nlohmann_json::nlohmann_json SuiteSparse::cholmod ZLIB::ZLIB)
