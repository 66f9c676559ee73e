include(GoogleTest)

add_executable(shadelab_tests
  test_agreement.cpp
  test_animation.cpp
  test_distribute.cpp
  test_camera.cpp
  test_cli.cpp
  test_compare.cpp
  test_curves.cpp
  test_hostile.cpp
  test_image.cpp
  test_input.cpp
  test_isa.cpp
  test_large_pages.cpp
  test_llvmpipe.cpp
  test_memory.cpp
  test_mesh.cpp
  test_modes.cpp
  test_models.cpp
  test_mpi.cpp
  test_normals.cpp
  test_numerics.cpp
  test_obj.cpp
  test_oracle.cpp
  oracle/oracle.cpp
  test_output.cpp
  test_raycast.cpp
  test_reference.cpp
  test_scanline.cpp
  test_scene.cpp
  test_shadows.cpp
  test_shading.cpp
  test_shapes.cpp
  test_sweep.cpp
  test_textures.cpp
  test_transform.cpp
  util.cpp
  $<TARGET_OBJECTS:shadelab_large_pages>)
# The tests read images back through OpenImageIO directly, independently of the image module.
target_link_libraries(shadelab_tests PRIVATE shadelab_internals GTest::gtest GTest::gtest_main PkgConfig::OIIO
  nlohmann_json::nlohmann_json ZLIB::ZLIB)
# Mesa's llvmpipe (OSMesa) as a second oracle (test_llvmpipe.cpp), where it is installed.
if(OSMESA_FOUND)
  target_sources(shadelab_tests PRIVATE ${CMAKE_SOURCE_DIR}/bench/llvmpipe.cpp)
  target_link_libraries(shadelab_tests PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(shadelab_tests PRIVATE SHADELAB_HAVE_OSMESA)
endif()
target_compile_definitions(shadelab_tests PRIVATE
  SHADELAB_EXE="$<TARGET_FILE:shadelab>"
  SHADELAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(shadelab_tests shadelab)

# Every test has a timeout that fits it, so that a hang fails in minutes. On this project's
# 2-core machines (docs/testing.md) the suite's tests take under 3 s each but the few below
# (5 to 20 s); under the sanitizers every test is a few times slower, and gets more.
if(SHADELAB_SANITIZE)
  set(test_timeout 120)
else()
  set(test_timeout 60)
endif()
set(slow_tests "Memory.*:Mpi.*:Output.SameRenderSameBytesInEveryFormat:Model.*:Isa.AnotherBuild*")
set(slow_timeout 170)
# Canary.* goes first: a shadow and a primary packet through the ray-cast core (test_isa.cpp).
# Every other test requires it, so that rays that never end (a kernel's hang, as Embree's
# coherent occlusion on AVX-512 was) fail the suite in one canary's timeout instead of one
# timeout for each test that casts rays; those tests are then "Not Run".
gtest_discover_tests(shadelab_tests TEST_FILTER "Canary.*" TEST_LIST canary_tests
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 30 FIXTURES_SETUP rays_end LABELS canary)
gtest_discover_tests(shadelab_tests TEST_FILTER "*-Canary.*:${slow_tests}" TEST_LIST unit_tests
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${test_timeout} FIXTURES_REQUIRED rays_end)
gtest_discover_tests(shadelab_tests TEST_FILTER "${slow_tests}" TEST_LIST slow_tests
  DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${slow_timeout} FIXTURES_REQUIRED rays_end)

# The ray-cast tests again under each of Embree's kernel sets (SHADELAB_EMBREE_CONFIG=isa=…,
# label `isa`): visibility, shadows, agreement, the oracle, llvmpipe. One the CPU cannot run
# (AVX-512 on an AVX2 machine) is skipped, each test saying why (tests/util.cpp: exit 77). Not under the
# sanitizers: Embree's kernels are not instrumented, and the native run covers shadelab's code.
if(NOT SHADELAB_SANITIZE)
  set(raycast_tests "Raycast.*:Shadows.*:Agreement.*:Oracle.*:Watertight.*:HardCases.*:Llvmpipe.*")
  foreach(isa sse4.2 avx avx2 avx512)
    # (One value a property: the module's PROPERTIES would split a list.)
    gtest_discover_tests(shadelab_tests TEST_FILTER "Canary.*" TEST_SUFFIX "/isa=${isa}"
      TEST_LIST canary_${isa}_tests DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT 30 FIXTURES_SETUP rays_end_${isa} FIXTURES_REQUIRED rays_end
                 LABELS isa SKIP_RETURN_CODE 77 ENVIRONMENT SHADELAB_EMBREE_CONFIG=isa=${isa})
    gtest_discover_tests(shadelab_tests TEST_FILTER "${raycast_tests}" TEST_SUFFIX "/isa=${isa}"
      TEST_LIST isa_${isa}_tests DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT ${test_timeout} FIXTURES_REQUIRED rays_end_${isa} LABELS isa
                 SKIP_RETURN_CODE 77 ENVIRONMENT SHADELAB_EMBREE_CONFIG=isa=${isa})
  endforeach()
endif()

# The installed package: a project of its own builds against it and renders (tests/consumer).
# Not in a sanitizer build, whose library needs the sanitizers' runtime linked by its consumer.
if(NOT SHADELAB_SANITIZE)
  add_test(NAME Package.AConsumerBuildsAgainstTheInstalledPackage
    COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/consumer
            -DPYTHON=$<$<TARGET_EXISTS:shadelab_python>:${Python_EXECUTABLE}>
            -P ${CMAKE_SOURCE_DIR}/tests/consumer/run.cmake)
  set_tests_properties(Package.AConsumerBuildsAgainstTheInstalledPackage PROPERTIES TIMEOUT 170
    FIXTURES_REQUIRED rays_end)
endif()

# The Python module's tests (tests/python, pytest), with Debian's interpreter, the module from
# build/python and the program beside it for the CLI's side of each comparison.
if(TARGET shadelab_python)
  add_test(NAME Python.Module
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/tests/python)
  set_tests_properties(Python.Module PROPERTIES TIMEOUT 170 FIXTURES_REQUIRED rays_end ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SHADELAB_EXE=$<TARGET_FILE:shadelab>;SHADELAB_SOURCE_DIR=${CMAKE_SOURCE_DIR};MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
endif()
