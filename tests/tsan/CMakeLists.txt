# The tsan preset's ITT collector (IttToTsan.cpp): loaded by libtbb through INTEL_LIBITTNOTIFY64.
add_library(mpscave_itt_tsan SHARED IttToTsan.cpp)
target_link_libraries(mpscave_itt_tsan PRIVATE mpscave_warnings)

# The preset's own checks (TsanSeesTbb.cpp): a loop's join is seen, a race between its bodies reported.
add_executable(mpscave_tsan_sees_tbb TsanSeesTbb.cpp)
target_link_libraries(mpscave_tsan_sees_tbb PRIVATE TBB::tbb mpscave_warnings)
add_dependencies(mpscave_tsan_sees_tbb mpscave_itt_tsan)
add_test(NAME Tsan.ParallelForJoinIsSeen COMMAND mpscave_tsan_sees_tbb ordered)
add_test(NAME Tsan.RaceBetweenLoopBodiesIsReported COMMAND mpscave_tsan_sees_tbb racing)
set_tests_properties(Tsan.RaceBetweenLoopBodiesIsReported PROPERTIES
                     PASS_REGULAR_EXPRESSION "ThreadSanitizer: data race"
                     FAIL_REGULAR_EXPRESSION "only one thread ran the loop")
