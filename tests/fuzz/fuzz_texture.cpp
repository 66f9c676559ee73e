// The texture decoder (src/texture_io.cpp): PNG by libpng and JPEG by libjpeg-turbo from bytes in
// memory, as a GLB's embedded images are decoded — every colour type and depth, headers that
// claim more than they hold, and sizes over the limits (a smaller scene budget here, so that an
// admitted image stays within the fuzzer's memory).
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "image/texture_io.h"
#include "shadelab/error.h"
#include "shadelab/texture.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace shadelab;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  TextureBudget budget;
  budget.limit = std::uint64_t(256) << 20;
  try {
    const auto t = decode_texture(bytes, "fuzz.png", budget);
    // Every texel is readable, and sampling stays inside.
    volatile float sink = 0;
    for (int y = 0; y < t->height; y += 1 + t->height / 16)
      for (int x = 0; x < t->width; x += 1 + t->width / 16) sink = sink + t->texel(x, y).x;
    sink = sink + t->sample(0.3f, -2.7f).y;
  } catch (const InputError& e) {
    fuzz::expect_located_message(e.what(), "fuzz.png");
  } catch (const std::exception& e) {
    fuzz::unexpected(e.what());
  }
  return 0;
}
