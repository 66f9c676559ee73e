// Textures decoded from their files or from bytes in memory (a GLB's embedded images): PNG by
// libpng and JPEG by libjpeg-turbo in process, with no temporary file and nothing printed;
// other formats (TGA, BMP, TIFF, EXR, HDR, …) from files, through the image module.
//
// Every texture's size is read from its header and checked before a texel is allocated: at
// most kMaxTextureSamples (width × height × the channels kept) a texture, and at most
// kMaxSceneTextureBytes for all the textures a scene keeps (TextureBudget, texture.h). A refusal is bad
// input (InputError), located by `where`.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "shadelab/error.h"
#include <string>

#include "shadelab/texture.h"

namespace shadelab {

// A texture refused for its size (the limits above): bad input that a render cannot go past, as
// it goes past a texture file that is missing or cannot be decoded.
class TextureLimitError : public InputError {
 public:
  using InputError::InputError;
};


// Decodes an encoded PNG or JPEG held in memory. `where` names it in errors.
std::shared_ptr<const Texture> decode_texture(const std::string& bytes, const std::string& where,
                                              TextureBudget& budget);
// Reads a texture file: PNG and JPEG (by their signatures) in process, the rest by the image
// module.
std::shared_ptr<const Texture> read_texture(const std::string& path, const std::string& where,
                                            TextureBudget& budget);
// read_texture for a PNG or JPEG file; nullptr (and nothing charged) for another format, which
// needs the image module. Safe on several threads at once, each with its own budget (sharing
// TextureBudget::shared).
std::shared_ptr<const Texture> read_texture_in_process(const std::string& path,
                                                       const std::string& where,
                                                       TextureBudget& budget);
// Charges `bytes` (what decoding `t` charged) to `budget`, as decoding it would have: throws
// TextureLimitError, with the message decoding would have given, when they do not fit.
void charge_texture(const Texture& t, std::uint64_t bytes, const std::string& where,
                    TextureBudget& budget);

}  // namespace shadelab
