# Writes a header that holds the text of INPUT as `inline constexpr char SYMBOL[]`.
# Run as: cmake -DINPUT=… -DOUTPUT=… -DSYMBOL=… -P embed.cmake
file(READ ${INPUT} text)
set(delim "SHADELAB_EMBED")
file(WRITE ${OUTPUT}
  "// Generated from ${INPUT} by cmake/embed.cmake; do not edit.\n#pragma once\n"
  "inline constexpr char ${SYMBOL}[] = R\"${delim}(${text})${delim}\";\n")
