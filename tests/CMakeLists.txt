include(GoogleTest)

add_executable(shadelab_tests
  test_agreement.cpp
  test_animation.cpp
  test_distribute.cpp
  test_camera.cpp
  test_cli.cpp
  test_compare.cpp
  test_curves.cpp
  test_image.cpp
  test_input.cpp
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
gtest_discover_tests(shadelab_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The installed package: a project of its own builds against it and renders (tests/consumer).
# Not in a sanitizer build, whose library needs the sanitizers' runtime linked by its consumer.
if(NOT SHADELAB_SANITIZE)
  add_test(NAME Package.AConsumerBuildsAgainstTheInstalledPackage
    COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/consumer
            -DPYTHON=$<$<TARGET_EXISTS:shadelab_python>:${Python_EXECUTABLE}>
            -P ${CMAKE_SOURCE_DIR}/tests/consumer/run.cmake)
  set_tests_properties(Package.AConsumerBuildsAgainstTheInstalledPackage PROPERTIES TIMEOUT 600)
endif()

# The Python module's tests (tests/python, pytest), with Debian's interpreter, the module from
# build/python and the program beside it for the CLI's side of each comparison.
if(TARGET shadelab_python)
  add_test(NAME Python.Module
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/tests/python)
  set_tests_properties(Python.Module PROPERTIES TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SHADELAB_EXE=$<TARGET_FILE:shadelab>;SHADELAB_SOURCE_DIR=${CMAKE_SOURCE_DIR};MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
endif()
