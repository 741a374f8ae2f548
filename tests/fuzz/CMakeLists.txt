# Fuzz targets (libFuzzer, clang only): the `fuzz` preset builds them with the address and undefined
# behaviour sanitizers and coverage in the libraries; scripts/fuzz runs them on the shipped files as seeds.
foreach(name Scene Display DTrack Files Cache)
  add_executable(mpscave_fuzz_${name} Fuzz${name}.cpp)
  target_link_libraries(mpscave_fuzz_${name} PRIVATE mpscave_sim mpscave_vr mpscave_render)
  target_compile_options(mpscave_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(mpscave_fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
