cmake_minimum_required(VERSION 3.20)
project(shadelab VERSION 0.1.0 LANGUAGES CXX)
include(GNUInstallDirs)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Position-independent code throughout, so that the library links into the Python module (a
# shared object). Hidden symbols and -fno-semantic-interposition keep its code what it was in
# the programs (which GCC builds as PIE): globals reached directly, not through the GOT, and
# calls within the library inlined as before.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
add_compile_options(-fno-semantic-interposition)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

# The CPU the code is compiled for: a portable baseline unless asked (scripts/setup.sh, which
# run.sh and test.sh use, asks for "native": the build machine's CPU, AVX-512 where it has it).
# The installed package records it (shadelab_MARCH, cmake/shadelabConfig.cmake.in). valgrind
# 3.19 (callgrind, for repeatable instruction counts) cannot run AVX-512 code: a profiling build
# sets x86-64-v3 (AVX2).
set(SHADELAB_MARCH "x86-64-v2" CACHE STRING "-march= for the library and programs (native, x86-64-v3, …)")
option(SHADELAB_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(SHADELAB_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; ASan and UBSan on)" OFF)

find_package(embree 3 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(glm REQUIRED)
find_package(assimp REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(ZLIB REQUIRED)  # the built-in PNG writer (src/image/png.cpp)
find_package(PNG REQUIRED)   # textures: PNG and JPEG decoded in process (src/image/texture_io.cpp)
find_package(JPEG REQUIRED)
find_package(nlohmann_json REQUIRED)
# Debian's OpenImageIOConfig.cmake names /usr/include/opencv4 and fails to generate without
# OpenCV; its pkg-config file has no such problem.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(OPENEXR REQUIRED IMPORTED_TARGET OpenEXR)
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)

option(SHADELAB_WERROR "Treat compiler warnings as errors (CI sets it: .ci/run)" OFF)
add_compile_options(-Wall -Wextra)
if(SHADELAB_WERROR)
  add_compile_options(-Werror)
endif()
if(SHADELAB_MARCH)
  add_compile_options(-march=${SHADELAB_MARCH})
endif()
if(SHADELAB_SANITIZE OR SHADELAB_FUZZ)
  # Any report fails: UBSan does not recover (it would only print and go on).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SHADELAB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SHADELAB_FUZZ needs clang (CXX=clang++): libFuzzer comes with it")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link -Wno-pass-failed)
endif()

# The built-in default scene and the teapot's patches are compiled into the binary, so that
# `shadelab render` works from any directory.
set(EMBED_DIR ${CMAKE_BINARY_DIR}/embedded)
function(embed_text input symbol)
  set(out ${EMBED_DIR}/${symbol}.h)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${out} -DSYMBOL=${symbol}
            -P ${CMAKE_SOURCE_DIR}/cmake/embed.cmake
    DEPENDS ${input} ${CMAKE_SOURCE_DIR}/cmake/embed.cmake
    COMMENT "Embedding ${input}")
  set(EMBEDDED_HEADERS ${EMBEDDED_HEADERS} ${out} PARENT_SCOPE)
endfunction()
embed_text(${CMAKE_SOURCE_DIR}/scenes/default.toml kDefaultSceneToml)
embed_text(${CMAKE_SOURCE_DIR}/scenes/teapot.bpt kTeapotPatches)
embed_text(${CMAKE_SOURCE_DIR}/bench/plot_sweep.py kPlotSweepPy)
add_custom_target(shadelab_embedded DEPENDS ${EMBEDDED_HEADERS})
# `shadelab --version`: the project's version and the git revision, checked at every build.
add_custom_target(shadelab_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_SOURCE_DIR} -DOUTPUT=${EMBED_DIR}/revision.h
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/revision.cmake
  BYPRODUCTS ${EMBED_DIR}/revision.h)

add_library(shadelab_lib
  src/analysis/compare.cpp
  src/analysis/sweep.cpp
  src/base/companion.cpp
  src/base/parallel.cpp
  src/base/error.cpp
  src/base/input.cpp
  src/base/memory.cpp
  src/base/progress.cpp
  src/base/share.cpp
  src/base/stats.cpp
  src/base/words.cpp
  src/cores/embree_device.cpp
  src/cores/embree_isa.cpp
  src/cores/raycast.cpp
  src/cores/reference.cpp
  src/cores/registry.cpp
  src/cores/scanline.cpp
  src/cores/scanline_bins.cpp
  src/cores/shadow_casters.cpp
  src/cores/shadow_maps.cpp
  src/cores/shadow_windows.cpp
  src/frame/film.cpp
  src/frame/render.cpp
  src/image/image.cpp
  src/image/output.cpp
  src/image/png.cpp
  src/image/texture_io.cpp
  src/mesh/load_mesh.cpp
  src/mesh/mesh.cpp
  src/mesh/mesh_wire.cpp
  src/mesh/mtl.cpp
  src/mesh/obj.cpp
  src/mesh/off.cpp
  src/mesh/ply.cpp
  src/scene/animation.cpp
  src/scene/camera.cpp
  src/scene/model_scene.cpp
  src/scene/objects.cpp
  src/scene/scene.cpp
  src/scene/shapes.cpp
  src/scene/teapot.cpp
  src/scene/transform.cpp
  src/shading/normals.cpp
  src/shading/prepare.cpp
  src/shading/shading.cpp
  src/shading/shadow_lanes.cpp
  src/shading/texture_lanes.cpp
  src/tile/hits.cpp)
add_dependencies(shadelab_lib shadelab_embedded shadelab-import shadelab-imageio shadelab-exr)
# The shading core's lane loops and the scanline core's spans vectorise only if GCC may
# speculate floating-point operations (no FP traps are used) and sqrt need not set errno: no
# other change to the arithmetic.
# toml++ is compiled into the scene reader from Debian's headers rather than linked from its
# library, so that floats are parsed by std::from_chars (TOML_FLOAT_CHARCONV): the library's
# build parses each through a std::stringstream, which was ~60 % of reading a curve of 10⁶
# control points (bench/curve_parse.sh). Both round correctly: the same doubles.
set_source_files_properties(src/scene/scene.cpp src/scene/objects.cpp
  PROPERTIES COMPILE_DEFINITIONS
  "TOML_HEADER_ONLY=1;TOML_FLOAT_CHARCONV=1")
set_source_files_properties(src/shading/shading.cpp src/shading/shadow_lanes.cpp
  src/shading/texture_lanes.cpp
  src/cores/scanline.cpp src/cores/scanline_bins.cpp
  src/cores/shadow_maps.cpp src/cores/shadow_casters.cpp src/cores/shadow_windows.cpp PROPERTIES
  COMPILE_OPTIONS "-fno-trapping-math;-fno-math-errno")
# include/shadelab: the installed headers, the library's surface; src: the layers' own headers,
# included as "layer/name.h".
target_include_directories(shadelab_lib PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> PRIVATE ${CMAKE_SOURCE_DIR}/src ${EMBED_DIR})
target_link_libraries(shadelab_lib
  PUBLIC glm::glm
  PRIVATE fmt::fmt OpenMP::OpenMP_CXX $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> embree
          ZLIB::ZLIB PNG::PNG JPEG::JPEG ${CMAKE_DL_LIBS})
set_target_properties(shadelab_lib PROPERTIES OUTPUT_NAME shadelab EXPORT_NAME shadelab)
# The library with its layers' headers (src/), for the program, the tests, the bench and the fuzz
# targets: what they use beyond the installed surface, and what those headers need.
add_library(shadelab_internals INTERFACE)
target_include_directories(shadelab_internals INTERFACE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(shadelab_internals INTERFACE shadelab_lib fmt::fmt OpenMP::OpenMP_CXX
  nlohmann_json::nlohmann_json)
# Programs outside the build tree find the importer beside themselves; the tests, the benchmarks
# and the fuzz targets, in subdirectories, find it here.
set_source_files_properties(src/mesh/load_mesh.cpp PROPERTIES COMPILE_DEFINITIONS
  "SHADELAB_IMPORTER_BUILD_PATH=\"$<TARGET_FILE:shadelab-import>\"")
set_source_files_properties(src/image/image.cpp PROPERTIES COMPILE_DEFINITIONS
  "SHADELAB_IMAGEIO_BUILD_PATH=\"$<TARGET_FILE:shadelab-imageio>\";SHADELAB_EXR_BUILD_PATH=\"$<TARGET_FILE:shadelab-exr>\"")

# The image I/O module: OpenImageIO is linked only here and loaded on first use (image.cpp), so
# that a process that writes no image does not pay the ~200 ms OpenImageIO costs to start.
add_library(shadelab-imageio MODULE src/imageio/oiio_codec.cpp)
target_link_libraries(shadelab-imageio PRIVATE PkgConfig::OIIO)
target_include_directories(shadelab-imageio PRIVATE src)
set_target_properties(shadelab-imageio PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden)
# EXR's own module: OpenEXR loads in ~4 ms where OpenImageIO's module takes ~300 (image.cpp).
add_library(shadelab-exr MODULE src/imageio/exr_codec.cpp)
target_link_libraries(shadelab-exr PRIVATE PkgConfig::OPENEXR)
target_include_directories(shadelab-exr PRIVATE src)
set_target_properties(shadelab-exr PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden)

# The programs' operator new (large blocks on huge pages): the program's, the importer's, and
# the tests' and the bench's, so that they run the allocator the program runs.
add_library(shadelab_large_pages OBJECT src/base/large_pages.cpp)

# The mesh importer process: Assimp runs only here, under limits (src/mesh/load_mesh.cpp).
add_executable(shadelab-import
  src/import/importer_main.cpp
  src/import/assimp_mesh.cpp
  src/base/error.cpp
  src/base/input.cpp
  src/base/memory.cpp
  src/mesh/mesh.cpp
  src/mesh/mesh_wire.cpp
  $<TARGET_OBJECTS:shadelab_large_pages>)
target_include_directories(shadelab-import PRIVATE include src)
target_link_libraries(shadelab-import PRIVATE glm::glm fmt::fmt assimp::assimp)

# The application layer (src/app/: render, compare, sweep, info as functions and result
# structs), compiled once for the program and the Python module; ranks.cpp is compiled for each,
# with MPI in the program alone.
add_library(shadelab_app OBJECT src/app/overrides.cpp src/app/still.cpp src/app/compare.cpp
  src/app/sweep.cpp src/app/info.cpp)
target_link_libraries(shadelab_app PRIVATE shadelab_internals)
add_executable(shadelab src/cli/main.cpp src/cli/commands.cpp src/cli/sweep.cpp
  src/app/ranks.cpp $<TARGET_OBJECTS:shadelab_app> $<TARGET_OBJECTS:shadelab_large_pages>)
# MPI (OpenMPI from Debian) for several processes (src/app/ranks.h); the binary runs alone too.
# MPI's calls are in a module, libshadelab-mpi.so (src/app/ranks_mpi.cpp), that the program
# loads only under mpirun: linked into the program, OpenMPI's libraries cost every process ~2 ms
# to load. Its C interface only (MPI_CXX_SKIP_MPICXX): the C++ bindings' library is not used.
set(MPI_CXX_SKIP_MPICXX TRUE)
find_package(MPI COMPONENTS CXX QUIET)
option(SHADELAB_MPI "Build the program with MPI (mpirun -n R shadelab …)" ${MPI_CXX_FOUND})
if(SHADELAB_MPI)
  find_package(MPI COMPONENTS CXX REQUIRED)
  add_library(shadelab-mpi MODULE src/app/ranks_mpi.cpp)
  target_link_libraries(shadelab-mpi PRIVATE MPI::MPI_CXX glm::glm)
  target_include_directories(shadelab-mpi PRIVATE src include)
  set_target_properties(shadelab-mpi PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden)
  add_dependencies(shadelab shadelab-mpi)
  target_compile_definitions(shadelab PRIVATE
    "SHADELAB_MPI_BUILD_PATH=\"$<TARGET_FILE:shadelab-mpi>\"")
  install(TARGETS shadelab-mpi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/shadelab)
endif()
add_dependencies(shadelab shadelab_embedded shadelab_revision)
target_include_directories(shadelab PRIVATE ${EMBED_DIR})
target_link_libraries(shadelab PRIVATE shadelab_internals CLI11::CLI11)
# --version names the -march= the program was built for.
set_source_files_properties(src/cli/main.cpp PROPERTIES
  COMPILE_DEFINITIONS "SHADELAB_MARCH_NAME=\"${SHADELAB_MARCH}\"")

# The Python module `shadelab` (python/shadelab_module.cpp), with pybind11 and NumPy from Debian,
# built into build/python and installed into P/lib/python3/dist-packages (Debian's Python path
# for P = /usr). It links the application layer the CLI runs, so that its arrays and figures
# are the CLI's.
# Debian's interpreter: a python3 earlier on PATH (pyenv, a venv) may lack NumPy or another ABI.
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
option(SHADELAB_PYTHON "Build the Python module" ${pybind11_FOUND})
# Not in a sanitizer build: Python would need the sanitizers' runtime preloaded.
if(SHADELAB_PYTHON AND NOT SHADELAB_FUZZ AND NOT SHADELAB_SANITIZE)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(shadelab_python MODULE NO_EXTRAS python/shadelab_module.cpp
    src/app/ranks.cpp $<TARGET_OBJECTS:shadelab_app>)
  set_target_properties(shadelab_python PROPERTIES OUTPUT_NAME shadelab
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python CXX_VISIBILITY_PRESET hidden)
  target_include_directories(shadelab_python PRIVATE src)
  target_link_libraries(shadelab_python PRIVATE shadelab_internals)
  # shadelab.__version__: the project's version, as `shadelab --version` gives it.
  target_compile_definitions(shadelab_python PRIVATE SHADELAB_MODULE_VERSION="${PROJECT_VERSION}")
  install(TARGETS shadelab_python LIBRARY DESTINATION lib/python3/dist-packages)
  set(SHADELAB_PYTHON_DIR_RECORDED "\${PACKAGE_PREFIX_DIR}/lib/python3/dist-packages")
endif()

# `cmake --install build --prefix P`: the program in P/bin, its companions in
# P/libexec/shadelab (where the program looks for them, companion.h), the library and its public
# headers, and the CMake package: find_package(shadelab) gives shadelab::shadelab.
include(CMakePackageConfigHelpers)
install(TARGETS shadelab RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS shadelab-import RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/shadelab)
install(TARGETS shadelab-imageio shadelab-exr LIBRARY DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/shadelab)
install(TARGETS shadelab_lib EXPORT shadelabTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/shadelab DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT shadelabTargets NAMESPACE shadelab:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/shadelab)
configure_package_config_file(cmake/shadelabConfig.cmake.in
  ${CMAKE_BINARY_DIR}/shadelabConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/shadelab)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/shadelabConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/shadelabConfig.cmake ${CMAKE_BINARY_DIR}/shadelabConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/shadelab)

if(SHADELAB_FUZZ)
  add_subdirectory(tests/fuzz)
else()
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
