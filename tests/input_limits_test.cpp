// Inputs refused cleanly before they can hurt (docs/security.md): only regular files of bounded
// size, images by signature with their CRCs and declared sizes checked before decoding, strict
// MovingAI headers whose sizes the data must back, a byte order mark handled.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <string>
#include <thread>

#include "rabrl/error.h"
#include "rabrl/io.h"
#include "test_util.h"

namespace rabrl {
namespace {
void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}
using test::ErrorOf;

std::string Be32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
          static_cast<char>(v)};
}
// A PNG chunk with a CRC computed here, independently of the reader.
std::string Chunk(const std::string& type, const std::string& data) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : type + data) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  }
  return Be32(static_cast<std::uint32_t>(data.size())) + type + data + Be32(c ^ 0xFFFFFFFFu);
}
std::string Ihdr(std::uint32_t w, std::uint32_t h) {
  return Chunk("IHDR", Be32(w) + Be32(h) + std::string("\x08\x02\x00\x00\x00", 5));
}
const std::string kSig("\x89PNG\r\n\x1a\n", 8);
}  // namespace

TEST(InputLimits, OnlyRegularFilesAreRead) {
  const std::string dir = test::TempDir("in_special");
  const std::string fifo = dir + "/demos.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Would block forever if it were opened.
  EXPECT_NE(ErrorOf([&] { io::ReadText(fifo); }).find("not a regular file"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { io::ReadText("/dev/zero"); }).find("not a regular file"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { io::ReadText(dir); }).find("not a regular file"), std::string::npos);
}

TEST(InputLimits, ImagesOnlyAsPngOrPgmBySignature) {
  const std::string dir = test::TempDir("in_sig");
  // A PIC file (stb_image's format sniffing aborted the process on such a one) named .png.
  WriteFile(dir + "/map.png", std::string("\x53\x80\xF6\x34", 4) + std::string(104, 'P'));
  EXPECT_NE(ErrorOf([&] { io::ReadImage(dir + "/map.png"); }).find("not a PNG or binary PGM"),
            std::string::npos);
  WriteFile(dir + "/g.pgm", "P5\n2 1\n255\n\x01\x02");
  const io::Image g = io::ReadImage(dir + "/g.pgm");
  EXPECT_EQ(g.width, 2);
  EXPECT_EQ(g.pixels[1], 2);
}

TEST(InputLimits, PngCrcErrorsAndTruncationAreRefused) {
  const std::string dir = test::TempDir("in_crc");
  // A valid 1 x 1 RGB PNG through the writer, then one byte of its pixel data flipped.
  io::WritePng(dir + "/ok.png", io::Image{1, 1, 3, {10, 20, 30}});
  std::ifstream in(dir + "/ok.png", std::ios::binary);
  std::string png((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(io::ReadImage(dir + "/ok.png").pixels[2], 30);
  std::string bad = png;
  bad[bad.find("IDAT") + 6] ^= 0x01;
  WriteFile(dir + "/bad.png", bad);
  EXPECT_NE(ErrorOf([&] { io::ReadImage(dir + "/bad.png"); }).find("fails its CRC"),
            std::string::npos);
  WriteFile(dir + "/cut.png", png.substr(0, png.size() - 12));  // no IEND
  EXPECT_NE(ErrorOf([&] { io::ReadImage(dir + "/cut.png"); }).find("IEND"), std::string::npos);
}

TEST(InputLimits, DeclaredImageSizesAreCheckedBeforeDecoding) {
  const std::string dir = test::TempDir("in_size");
  // Declared sizes over the limits, a few bytes of data: refused on the header alone (a 16000^2
  // one took 6 GB before the first pixel was checked).
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{40000, 1}, {16000, 16000}}) {
    WriteFile(dir + "/big.png", kSig + Ihdr(w, h) + Chunk("IDAT", "x") + Chunk("IEND", ""));
    const std::string e = ErrorOf([&] { io::ReadImage(dir + "/big.png"); });
    EXPECT_NE(e.find(std::to_string(w) + " x " + std::to_string(h) + " pixels, over the limit"),
              std::string::npos)
        << e;
  }
}

TEST(InputLimits, MovingAiHeadersAreStrictAndBackedByData) {
  const std::string dir = test::TempDir("in_movingai");
  auto error_of = [&](const std::string& text) {
    WriteFile(dir + "/m.map", text);
    return ErrorOf([&] { io::ReadMap(dir + "/m.map"); });
  };
  EXPECT_EQ(error_of("type octile\nheight 2\nwidth 3\nmap\n...\n.@.\n"), "");
  EXPECT_NE(error_of("type octile\nheight 2\nwidth 64.5\nmap\n...\n...\n").find("whole number"),
            std::string::npos);
  EXPECT_NE(error_of("type octile\n\nheight 2\nwidth 3\nmap\n...\n...\n").find("m.map:2"),
            std::string::npos);
  EXPECT_NE(error_of("type octile\nheight 2\nwidth 3\nmap\n...\n...\n...\n").find("past the"),
            std::string::npos);
  // 43 bytes that declare 50000 x 50000 (2.5e9 cells): refused at once, nothing allocated.
  EXPECT_NE(error_of("type octile\nheight 50000\nwidth 50000\nmap\n..\n").find("whole number"),
            std::string::npos);
  EXPECT_NE(error_of("type octile\nheight 3000\nwidth 3000\nmap\n...\n").find("only"),
            std::string::npos);
}

TEST(InputLimits, AByteOrderMarkDoesNotHideTheFirstColumn) {
  const std::string dir = test::TempDir("in_bom");
  io::WriteMap(test::CharMap({"....", "....", "...."}), dir + "/m");
  const FeatureMap m = io::ReadMap(dir + "/m.yaml");
  WriteFile(dir + "/d.csv",
            "\xEF\xBB\xBF"
            "demo,x,y\na,0.5,0.5\na,3.5,0.5\nb,0.5,2.5\nb,3.5,2.5\n");
  const auto demos = io::ReadDemonstrations(dir + "/d.csv", m);
  ASSERT_EQ(demos.size(), 2u);
  EXPECT_EQ(demos[0].name, "a");
  EXPECT_EQ(demos[1].name, "b");
}

TEST(InputLimits, AmbiguousYamlIsRefused) {
  const std::string dir = test::TempDir("in_yaml");
  io::WriteMap(test::CharMap({"g.", "m."}), dir + "/m");
  std::ifstream in(dir + "/m.yaml");
  const std::string yaml((std::istreambuf_iterator<char>(in)), {});
  // A second resolution (yaml-cpp would keep the first, silently).
  WriteFile(dir + "/dup.yaml", yaml + "resolution: 0.1\n");
  EXPECT_NE(ErrorOf([&] { io::ReadMap(dir + "/dup.yaml"); }).find("key 'resolution' given twice"),
            std::string::npos);
  WriteFile(dir + "/both.yaml", yaml + "layers:\n  - {name: slope, image: m.png}\n");
  EXPECT_NE(ErrorOf([&] { io::ReadMap(dir + "/both.yaml"); }).find("not several"),
            std::string::npos);
}

TEST(InputLimits, ANpyCostmapMustBeTwoDimensional) {
  const std::string dir = test::TempDir("in_npy");
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }";
  header.append(128 - 10 - header.size() - 1, ' ');  // magic + len + header = 128 bytes
  header += '\n';
  std::string npy = std::string("\x93NUMPY\x01\x00", 8) + static_cast<char>(header.size()) + '\0' +
                    header + std::string(2 * 3 * 4 * 4, '\0');
  WriteFile(dir + "/c.npy", npy);
  EXPECT_NE(ErrorOf([&] { io::ReadCostmap(dir + "/c.npy"); }).find("2-D shape"), std::string::npos);
}

}  // namespace rabrl
