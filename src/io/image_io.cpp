#include <stb_image.h>
#include <stb_image_write.h>

#include <array>
#include <cstdint>
#include <cstring>

#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {
namespace {

const char kPngSignature[] = "\x89PNG\r\n\x1a\n";

std::uint32_t Crc32(const unsigned char* p, std::size_t n) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::uint32_t BigEndian32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         p[3];
}

// Every chunk's length within the file and its CRC right; IHDR first and IEND last.
void CheckPngChunks(const std::string& path, const std::string& bytes) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t at = 8;
  bool first = true, ended = false;
  while (at < bytes.size() && !ended) {
    if (bytes.size() - at < 12)
      throw Error(path + ": PNG truncated (a chunk header at byte " + std::to_string(at) + ")");
    const std::uint32_t len = BigEndian32(b + at);
    if (len > bytes.size() - at - 12)
      throw Error(path + ": PNG chunk at byte " + std::to_string(at) +
                  " runs past the end of the file");
    const std::string type(bytes.data() + at + 4, 4);
    if (first && type != "IHDR") throw Error(path + ": PNG does not start with IHDR");
    if (Crc32(b + at + 4, len + 4) != BigEndian32(b + at + 8 + len))
      throw Error(path + ": PNG chunk '" + type + "' at byte " + std::to_string(at) +
                  " fails its CRC (the file is damaged)");
    ended = type == "IEND";
    first = false;
    at += 12 + len;
  }
  if (!ended) throw Error(path + ": PNG has no IEND chunk (truncated)");
}
}  // namespace

Image ReadImage(const std::string& path) {
  const std::string bytes = ReadBytes(path);
  // Only the formats documented for maps, recognised by their signature: stb_image would sniff
  // any of its formats, and one of them (PIC) aborted the process on a malformed file.
  const bool png = bytes.compare(0, 8, std::string(kPngSignature, 8)) == 0;
  const bool pgm = bytes.size() >= 3 && bytes[0] == 'P' && bytes[1] == '5' &&
                   std::strchr(" \t\r\n", bytes[2]) != nullptr;
  if (!png && !pgm) throw Error(path + ": not a PNG or binary PGM (P5) image");
  if (png) CheckPngChunks(path, bytes);
  const auto* data = reinterpret_cast<const stbi_uc*>(bytes.data());
  const int len = static_cast<int>(bytes.size());
  // The declared size, from IHDR (bytes 16-23, the chunks already checked) or the PGM header.
  std::int64_t w = 0, h = 0;
  int iw = 0, ih = 0, n = 0;
  if (png) {
    const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
    w = BigEndian32(b + 16);
    h = BigEndian32(b + 20);
  } else if (stbi_info_from_memory(data, len, &iw, &ih, &n)) {
    w = iw;
    h = ih;
  }
  if (w <= 0 || h <= 0) throw Error(path + ": cannot read the image's size");
  if (w > kMaxImageSide || h > kMaxImageSide || w * h > kMaxImagePixels)
    throw Error(path + ": image of " + std::to_string(w) + " x " + std::to_string(h) +
                " pixels, over the limit of " + std::to_string(kMaxImageSide) + " a side and " +
                std::to_string(kMaxImagePixels) + " pixels (docs/security.md)");
  int wi = 0, hi = 0;
  unsigned char* pixels = stbi_load_from_memory(data, len, &wi, &hi, &n, 0);
  if (!pixels) throw Error(path + ": cannot read image (" + stbi_failure_reason() + ")");
  Image img{wi, hi, n,
            std::vector<unsigned char>(pixels, pixels + static_cast<std::size_t>(wi) * hi * n)};
  stbi_image_free(pixels);
  return img;
}

namespace {
void AppendBytes(void* ctx, void* data, int size) {
  auto* out = static_cast<std::string*>(ctx);
  out->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
}
}  // namespace

void WritePng(const std::string& path, const Image& image) {
  std::string bytes;
  if (!stbi_write_png_to_func(AppendBytes, &bytes, image.width, image.height, image.channels,
                              image.pixels.data(), image.width * image.channels))
    throw Error(path + ": PNG encoding failed");
  WriteTextAtomic(path, bytes);
}

}  // namespace rabrl::io
