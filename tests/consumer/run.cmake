# cmake -DBUILD=<shadelab build dir> -DWORK=<scratch dir> -P run.cmake: installs the build into
# WORK/prefix, checks the installed surface (at most 16 headers, none including OpenMP,
# nlohmann or a header that is not installed; the package records its -march), builds
# tests/consumer against the installed package alone (compiled without OpenMP's flags), runs it
# (it checks a pixel in closed form and writes a PNG) and checks the PNG. Any failure is fatal.
file(REMOVE_RECURSE ${WORK})
foreach(step
    "${CMAKE_COMMAND};--install;${BUILD};--prefix;${WORK}/prefix"
    "${CMAKE_COMMAND};-S;${CMAKE_CURRENT_LIST_DIR};-B;${WORK}/build;-DCMAKE_PREFIX_PATH=${WORK}/prefix;-DCMAKE_BUILD_TYPE=Release;-DCMAKE_EXPORT_COMPILE_COMMANDS=ON"
    "${CMAKE_COMMAND};--build;${WORK}/build"
    "${WORK}/build/consumer;${WORK}/out.png"
    "${WORK}/prefix/bin/shadelab;info")
  execute_process(COMMAND ${step} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "${step}: exit ${code}\n${out}\n${err}")
  endif()
endforeach()
file(GLOB headers ${WORK}/prefix/include/shadelab/*)
list(LENGTH headers count)
if(count GREATER 16)
  message(FATAL_ERROR "${count} headers installed; the surface is at most 16")
endif()
foreach(h ${headers})
  file(STRINGS ${h} includes REGEX "^#include")
  foreach(line ${includes})
    if(line MATCHES "omp.h|nlohmann" OR (line MATCHES "\"" AND NOT line MATCHES "\"shadelab/"))
      message(FATAL_ERROR "${h}: ${line}: not a header of the installed surface")
    endif()
    if(line MATCHES "\"shadelab/([a-z_]+\\.h)\"" AND NOT EXISTS ${WORK}/prefix/include/shadelab/${CMAKE_MATCH_1})
      message(FATAL_ERROR "${h}: ${line}: not installed")
    endif()
  endforeach()
endforeach()
file(READ ${WORK}/build/compile_commands.json commands)
if(commands MATCHES "fopenmp")
  message(FATAL_ERROR "the consumer was compiled with OpenMP's flags:\n${commands}")
endif()
file(GLOB_RECURSE config ${WORK}/prefix/*/shadelabConfig.cmake)
file(STRINGS ${config} march REGEX "set\\(shadelab_MARCH")
if(NOT march)
  message(FATAL_ERROR "${config} does not record the -march it was built for")
endif()
file(SIZE ${WORK}/out.png size)
if(size LESS 100)
  message(FATAL_ERROR "out.png is ${size} bytes")
endif()
# The installed Python module, where the build has one (-DPYTHON=its interpreter): imported from
# the path the package records, it renders a model to EXR, which takes the installed image module.
file(STRINGS ${config} python_dir REGEX "set\\(shadelab_PYTHON_DIR")
if(PYTHON AND python_dir)
  file(GLOB module ${WORK}/prefix/lib/python3/dist-packages/shadelab*.so)
  if(NOT module)
    message(FATAL_ERROR "the package records a Python module, and none is installed")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${WORK}/prefix/lib/python3/dist-packages
      ${PYTHON} -c "import shadelab, sys; assert shadelab.__file__.startswith(sys.argv[1]), shadelab.__file__; s = shadelab.load(sys.argv[2]); shadelab.write(sys.argv[3], shadelab.render(s, width=64, height=48))"
      ${WORK}/prefix ${CMAKE_CURRENT_LIST_DIR}/../../scenes/models/bunny.off ${WORK}/py.exr
    WORKING_DIRECTORY ${WORK} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0 OR NOT EXISTS ${WORK}/py.exr)
    message(FATAL_ERROR "the installed Python module: exit ${code}\n${out}\n${err}")
  endif()
endif()
message(STATUS "the consumer built against the installed package and rendered")
