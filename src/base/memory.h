// What a run may use: the machine's available memory, and the estimate of a frame's memory
// checked against it before the frame allocates anything.
#pragma once

#include <cstdint>
#include <string>

namespace shadelab {

// MemAvailable from /proc/meminfo, lowered to the address-space limit (ulimit -v) when there
// is one; UINT64_MAX when neither can be read.
std::uint64_t available_memory();

// "4 GiB", "64 MiB", "1.5 KiB": a byte count as a reader says it.
std::string human_bytes(double bytes);

}  // namespace shadelab
