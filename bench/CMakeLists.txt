set(BENCH_SOURCES bench_main.cpp embree_floor.cpp)
if(OSMESA_FOUND)
  list(APPEND BENCH_SOURCES llvmpipe.cpp)
endif()
add_executable(shadelab_bench ${BENCH_SOURCES} $<TARGET_OBJECTS:shadelab_large_pages>)
target_link_libraries(shadelab_bench PRIVATE shadelab_internals embree benchmark::benchmark)
target_compile_definitions(shadelab_bench PRIVATE SHADELAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SHADELAB_MARCH_NAME="${SHADELAB_MARCH}")
if(OSMESA_FOUND)
  target_link_libraries(shadelab_bench PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(shadelab_bench PRIVATE SHADELAB_HAVE_OSMESA)
endif()

# The time-to-image baseline (bench/time_to_image.py): a minimal Embree program, no shadelab code.
add_executable(embree_still embree_still.cpp)
target_link_libraries(embree_still PRIVATE embree OpenMP::OpenMP_CXX)

# --scene takes what `shadelab render` takes: a model file is benchmarked as its framed scene.
add_test(NAME Bench.TheSceneFlagTakesAModelFile
  COMMAND shadelab_bench --scene ${CMAKE_SOURCE_DIR}/scenes/models/bunny.off
          --benchmark_list_tests=true)
set_tests_properties(Bench.TheSceneFlagTakesAModelFile PROPERTIES
  PASS_REGULAR_EXPRESSION "render/bunny/phong/1280x720/scanline/threads:2" TIMEOUT 30)
