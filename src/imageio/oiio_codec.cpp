// libshadelab-imageio.so: shadelab's image I/O through OpenImageIO (src/image/image_codec.h).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "image/image_codec.h"

namespace shadelab {
namespace {

class OiioCodec final : public ImageCodec {
 public:
  bool can_write(const std::string& path) const override {
    return OIIO::ImageOutput::create(path) != nullptr;
  }

  std::string write(const std::string& path, const std::string& file_path, bool in_memory,
                    const Pixels& pixels, const std::string& date_time,
                    std::vector<unsigned char>& bytes) const override {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) return "cannot write images of this type";
    const OIIO::TypeDesc type = pixels.linear ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
    OIIO::ImageSpec spec(pixels.width, pixels.height, 3, type);
    spec.attribute("oiio:ColorSpace", pixels.linear ? "linear" : "sRGB");
    spec.attribute("Software", "shadelab");
    spec.attribute("DateTime", date_time);
    spec.attribute("png:compressionLevel", pixels.png_compression);
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    void* proxy_ptr = &proxy;
    if (in_memory) spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
    bool ok = out->open(in_memory ? path : file_path, spec);
    if (ok) {
      ok = out->write_image(type, pixels.data);
      ok = out->close() && ok;
    }
    if (ok && !(in_memory && bytes.empty())) return "";
    const std::string why = out->geterror();
    return why.empty() ? "the encoder failed" : why;
  }

  std::string read(const std::string& path, Decoded& d, const Accept& accept) const override {
    // A base colour is not premultiplied: OpenImageIO would associate alpha unless told not to.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) return OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    const OIIO::TypeDesc::BASETYPE base = OIIO::TypeDesc::BASETYPE(spec.format.basetype);
    const bool is_float = base == OIIO::TypeDesc::FLOAT || base == OIIO::TypeDesc::HALF ||
                          base == OIIO::TypeDesc::DOUBLE;
    d.width = spec.width, d.height = spec.height;
    d.channels = spec.nchannels >= 3 ? 3 : 1;  // grey, grey + alpha: grey
    d.bits = is_float ? 32 : base == OIIO::TypeDesc::UINT8 || base == OIIO::TypeDesc::INT8 ? 8 : 16;
    const std::string space = spec.get_string_attribute("oiio:ColorSpace");
    d.linear = is_float || space == "linear" || space == "Linear";
    if (spec.nchannels <= 0) return "the file has no channels";
    if (!accept(d.width, d.height, d.channels, d.bits / 8)) return "refused";
    const std::size_t n = std::size_t(spec.width) * std::size_t(spec.height) * d.channels;
    bool ok;
    if (d.bits == 8) {
      d.codes.resize(n);
      ok = in->read_image(0, 0, 0, d.channels, OIIO::TypeDesc::UINT8, d.codes.data());
    } else if (d.bits == 16) {
      d.codes16.resize(n);
      ok = in->read_image(0, 0, 0, d.channels, OIIO::TypeDesc::UINT16, d.codes16.data());
    } else {
      d.values.resize(n);
      ok = in->read_image(0, 0, 0, d.channels, OIIO::TypeDesc::FLOAT, d.values.data());
    }
    return ok ? "" : in->geterror();
  }
};

}  // namespace
}  // namespace shadelab

extern "C" __attribute__((visibility("default"))) const shadelab::ImageCodec*
shadelab_image_codec_v1() {
  static const shadelab::OiioCodec codec;
  return &codec;
}
