#include <stb_image.h>
#include <stb_image_write.h>

#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {

Image ReadImage(const std::string& path) {
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 0);
  if (!data) throw Error(path + ": cannot read image (" + stbi_failure_reason() + ")");
  Image img{w, h, n, std::vector<unsigned char>(data, data + static_cast<std::size_t>(w) * h * n)};
  stbi_image_free(data);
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
