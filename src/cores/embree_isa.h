// Which of Embree's kernels run: the instruction sets this CPU offers Embree, the device
// configuration a user adds through SHADELAB_EMBREE_CONFIG (checked before Embree sees it), and
// the kernel set that follows. Embree 3 picks the widest set the CPU has among those it was
// built with (Debian's: SSE2, SSE4.2, AVX, AVX2, AVX-512) unless `isa=` or `max_isa=` says
// otherwise; it takes an unknown name for SSE2 and an ISA the CPU lacks as given (a SIGILL
// later), so shadelab refuses both first.
#pragma once

#include <string>
#include <string_view>

namespace shadelab {

enum class EmbreeIsa { Sse2, Sse42, Avx, Avx2, Avx512 };

// "sse2", "sse4.2", "avx", "avx2", "avx512": Embree's own names for its kernel sets.
const char* name_of(EmbreeIsa isa);

// Whether this CPU (and its OS, which must save the wider registers) can run `isa`'s kernels,
// by the feature bits Embree itself asks of each (AVX-512: F, DQ, CD, BW and VL).
bool cpu_runs(EmbreeIsa isa);

// The widest kernel set this CPU runs.
EmbreeIsa cpu_embree_isa();

// The environment's SHADELAB_EMBREE_CONFIG ("" when unset): Embree's device configuration,
// settings separated by commas (docs/cli.md). Throws InputError naming the variable when an
// `isa=` or `max_isa=` names no kernel set of Embree's or one this CPU cannot run.
std::string embree_user_config();

// The kernel set Embree runs under `user_config` (as embree_user_config gives it) on this CPU.
EmbreeIsa embree_isa(std::string_view user_config);

// The configuration shadelab gives rtcNewDevice: threads=N (N > 0) and then the user's, whose
// settings, coming later, win.
std::string embree_device_config(int threads, const std::string& user_config);
std::string embree_device_config(int threads);  // with embree_user_config()

// One line for logs and --version: "Embree 3.13.5, avx2 kernels (CPU: AMD EPYC, up to avx2)".
std::string embree_summary();

}  // namespace shadelab
