// libshadelab-exr.so: OpenEXR images through OpenEXR itself (src/image/image_codec.h). OpenEXR's
// five libraries load in ~4 ms; OpenImageIO's module, which reads and writes EXR too, loads 260
// in ~300 ms, most of a still's time when its output is an EXR.
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>

#include <cstring>
#include <exception>
#include <memory>

#include "image/image_codec.h"

namespace shadelab {
namespace {

constexpr const char* kRgb[3] = {"R", "G", "B"};

// An EXR into memory (ImageCodec::write's in_memory): OpenEXR seeks back to write the line
// offset table, so the stream is a vector with a write position.
class MemoryStream final : public Imf::OStream {
 public:
  explicit MemoryStream(std::vector<unsigned char>& bytes)
      : Imf::OStream("memory"), bytes_(bytes) {}
  void write(const char c[], int n) override {
    const std::size_t end = at_ + std::size_t(n);
    if (end > bytes_.size()) bytes_.resize(end);
    std::memcpy(bytes_.data() + at_, c, std::size_t(n));
    at_ = end;
  }
  std::uint64_t tellp() override { return at_; }
  void seekp(std::uint64_t pos) override { at_ = std::size_t(pos); }

 private:
  std::vector<unsigned char>& bytes_;
  std::size_t at_ = 0;
};

class ExrCodec final : public ImageCodec {
 public:
  bool can_write(const std::string&) const override { return true; }

  // 32-bit float R, G, B, ZIP-compressed as OpenImageIO writes them; "Software" and, when
  // asked for, capDate.
  std::string write(const std::string&, const std::string& file_path, bool in_memory,
                    const Pixels& pixels, const std::string& date_time,
                    std::vector<unsigned char>& bytes) const override {
    if (!pixels.linear) return "an EXR holds linear floats";
    try {
      // ZIP's blocks of 16 rows compressed by OpenEXR's own pool (89 → 58–79 ms for a 1080p
      // image with two threads).
      if (Imf::globalThreadCount() != pixels.threads) Imf::setGlobalThreadCount(pixels.threads);
      Imf::Header header(pixels.width, pixels.height);
      header.compression() = Imf::ZIP_COMPRESSION;
      for (const char* c : kRgb) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
      header.insert("Software", Imf::StringAttribute("shadelab"));
      if (!date_time.empty()) Imf::addCapDate(header, date_time);
      char* const base = static_cast<char*>(const_cast<void*>(pixels.data));
      const std::size_t pixel = 3 * sizeof(float), row = pixel * std::size_t(pixels.width);
      Imf::FrameBuffer frame;
      for (int c = 0; c < 3; ++c)
        frame.insert(kRgb[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), pixel, row));
      MemoryStream memory(bytes);
      // Closed (its line offsets written) when it goes out of scope.
      const std::unique_ptr<Imf::OutputFile> file =
          in_memory ? std::make_unique<Imf::OutputFile>(memory, header)
                    : std::make_unique<Imf::OutputFile>(file_path.c_str(), header);
      file->setFrameBuffer(frame);
      file->writePixels(pixels.height);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }

  // An EXR with R, G and B (or Y: grey) channels, as floats. Anything else — no such channels,
  // a deep or multi-part file, a broken one — says why, and image.cpp asks OpenImageIO instead.
  std::string read(const std::string& path, Decoded& d, const Accept& accept) const override {
    try {
      Imf::InputFile file(path.c_str());
      const Imf::Header& header = file.header();
      const Imath::Box2i window = header.dataWindow();
      const Imf::ChannelList& channels = header.channels();
      const bool rgb = channels.findChannel("R") && channels.findChannel("G") &&
                       channels.findChannel("B");
      if (!rgb && !channels.findChannel("Y")) return "no R, G, B or Y channel";
      d.width = window.max.x - window.min.x + 1;
      d.height = window.max.y - window.min.y + 1;
      d.channels = rgb ? 3 : 1;
      d.bits = 32;
      d.linear = true;
      if (d.width <= 0 || d.height <= 0) return "the file has no pixels";
      if (!accept(d.width, d.height, d.channels, 4)) return "refused";
      d.values.assign(std::size_t(d.width) * std::size_t(d.height) * std::size_t(d.channels), 0.f);
      const std::size_t pixel = std::size_t(d.channels) * sizeof(float);
      const std::size_t row = pixel * std::size_t(d.width);
      // The slices' origin is pixel (0, 0) of the data window's coordinates.
      char* const origin = reinterpret_cast<char*>(d.values.data()) -
                           std::ptrdiff_t(window.min.x) * std::ptrdiff_t(pixel) -
                           std::ptrdiff_t(window.min.y) * std::ptrdiff_t(row);
      Imf::FrameBuffer frame;
      for (int c = 0; c < d.channels; ++c)
        frame.insert(rgb ? kRgb[c] : "Y",
                     Imf::Slice(Imf::FLOAT, origin + c * sizeof(float), pixel, row));
      file.setFrameBuffer(frame);
      file.readPixels(window.min.y, window.max.y);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }
};

}  // namespace
}  // namespace shadelab

extern "C" __attribute__((visibility("default"))) const shadelab::ImageCodec*
shadelab_exr_codec_v1() {
  static const shadelab::ExrCodec codec;
  return &codec;
}
