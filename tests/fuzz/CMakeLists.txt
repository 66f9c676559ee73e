# libFuzzer targets (clang, -DSHADELAB_FUZZ=ON; scripts/fuzz.sh builds and runs them). The
# library is instrumented by the top-level fuzzer-no-link flags; each target links libFuzzer.
foreach(target scene off obj import wire texture pattern reference)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE shadelab_internals)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_${target} shadelab-import)
endforeach()
