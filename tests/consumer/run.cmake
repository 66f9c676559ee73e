# cmake -DBUILD=<shadelab build dir> -DWORK=<scratch dir> -P run.cmake: installs the build into
# WORK/prefix, builds tests/consumer against the installed package alone, runs it (it checks a
# pixel in closed form and writes a PNG) and checks the PNG. Any failure is fatal.
file(REMOVE_RECURSE ${WORK})
foreach(step
    "${CMAKE_COMMAND};--install;${BUILD};--prefix;${WORK}/prefix"
    "${CMAKE_COMMAND};-S;${CMAKE_CURRENT_LIST_DIR};-B;${WORK}/build;-DCMAKE_PREFIX_PATH=${WORK}/prefix;-DCMAKE_BUILD_TYPE=Release"
    "${CMAKE_COMMAND};--build;${WORK}/build"
    "${WORK}/build/consumer;${WORK}/out.png"
    "${WORK}/prefix/bin/shadelab;info")
  execute_process(COMMAND ${step} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "${step}: exit ${code}\n${out}\n${err}")
  endif()
endforeach()
file(SIZE ${WORK}/out.png size)
if(size LESS 100)
  message(FATAL_ERROR "out.png is ${size} bytes")
endif()
message(STATUS "the consumer built against the installed package and rendered")
