# Tests of mpscave_sim, one file per unit.
add_executable(mpscave_sim_tests
  KernelTest.cpp
  OperatorsTest.cpp
  NeighbourGridTest.cpp
  SceneTest.cpp
  PressureSolverTest.cpp
  BlockSymmetricGaussSeidelTest.cpp
  EnvelopeCholeskyTest.cpp
  HydrostaticTest.cpp
  RunOffTest.cpp
  MovingBodyTest.cpp
  DamBreak2dTest.cpp
  StudyGuardTest.cpp
  ParticleCacheTest.cpp
  DamBreak3dTest.cpp
  FailureTest.cpp
  CollisionTest.cpp
  ParticleOutputTest.cpp
  ParticleSetupTest.cpp
  OpenBoundaryTest.cpp
  SolidBoxesTest.cpp
  DistanceWallsTest.cpp)
target_link_libraries(mpscave_sim_tests PRIVATE mpscave_sim mpscave_warnings GTest::gtest_main TBB::tbb)
# The solver's header-only pieces (BlockSymmetricGaussSeidelTest.cpp and EnvelopeCholeskyTest.cpp test
# two directly).
target_include_directories(mpscave_sim_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)
target_compile_definitions(mpscave_sim_tests PRIVATE MPSCAVE_SHARED_DATA="${MPSCAVE_SHARED_DATA}"
                                                     MPSCAVE_ASSETS="${MPSCAVE_ASSETS}")
gtest_discover_tests(mpscave_sim_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${MPSCAVE_TEST_TIMEOUT})
