#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "csv.h"
#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {

std::uint64_t CheckRegularFile(const std::string& path) {
  // Only regular files: a FIFO would block and a device (/dev/zero) never end.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw Error(path + ": cannot open file");
  if (!S_ISREG(st.st_mode)) throw Error(path + ": not a regular file");
  return static_cast<std::uint64_t>(st.st_size);
}

std::string ReadBytes(const std::string& path) {
  // The size is checked before anything is read.
  const std::uint64_t size = CheckRegularFile(path);
  if (size > kMaxInputBytes)
    throw Error(path + ": " + std::to_string(size) + " bytes, over the input limit of " +
                std::to_string(kMaxInputBytes) + " (docs/security.md)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open file");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (in.gcount() != static_cast<std::streamsize>(bytes.size()))
    throw Error(path + ": cannot read file");
  return bytes;
}

std::string ReadText(const std::string& path) {
  std::string text = ReadBytes(path);
  // A UTF-8 byte order mark (spreadsheets write one) is not part of the first field.
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
  return text;
}

double ParseNumber(const std::string& text, const std::string& where) {
  std::size_t a = text.find_first_not_of(" \t\r\n");
  std::size_t b = text.find_last_not_of(" \t\r\n");
  if (a == std::string::npos) throw Error(where + ": empty value where a number was expected");
  const std::string t = text.substr(a, b - a + 1);
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || errno == ERANGE)
    throw Error(where + ": '" + t + "' is not a number");
  if (!std::isfinite(v)) throw Error(where + ": '" + t + "' is not a finite number");
  return v;
}

std::vector<double> ParseNumberList(const std::string& spec, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(ParseNumber(item, what));
  if (out.empty()) throw Error(what + ": empty list");
  return out;
}

std::array<double, 2> ParsePoint(const std::string& spec, const std::string& what) {
  const auto v = ParseNumberList(spec, what);
  if (v.size() != 2) throw Error(what + ": expected x,y, got '" + spec + "'");
  return {v[0], v[1]};
}

std::vector<double> ParseNamedValues(const std::string& spec, const std::vector<std::string>& names,
                                     const std::string& what) {
  std::vector<double> out(names.size(), 0.0);
  std::vector<bool> seen(names.size(), false);
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw Error(what + ": '" + item + "' is not of the form name=value");
    std::string name = item.substr(0, eq);
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(' ') + 1);
    std::size_t f = 0;
    while (f < names.size() && names[f] != name) ++f;
    if (f == names.size()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ",") + n;
      throw Error(what + ": unknown feature '" + name + "' (features: " + known + ")");
    }
    if (seen[f]) throw Error(what + ": feature '" + name + "' given twice");
    seen[f] = true;
    out[f] = ParseNumber(item.substr(eq + 1), what + " (" + name + ")");
  }
  for (std::size_t f = 0; f < names.size(); ++f)
    if (!seen[f]) throw Error(what + ": no value for feature '" + names[f] + "'");
  return out;
}

std::string DirName(const std::string& path) {
  const auto p = std::filesystem::path(path).parent_path();
  return p.empty() ? "." : p.string();
}

void MakeDirs(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir + ": cannot create directory: " + ec.message());
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string item;
  std::stringstream ss(line);
  while (std::getline(ss, item, ',')) {
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t\r") + 1);
    out.push_back(item);
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

bool IsBlankOrComment(const std::string& line) {
  return line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#';
}

CsvTable::CsvTable(const std::string& path) : path_(path), in_(ReadText(path)) {
  std::string line;
  while (header_.empty() && std::getline(in_, line)) {
    ++lineno_;
    if (!IsBlankOrComment(line)) header_ = SplitCsvLine(line);
  }
  header_line_ = lineno_;
}

int CsvTable::column(const std::string& name) const {
  for (std::size_t k = 0; k < header_.size(); ++k)
    if (header_[k] == name) return static_cast<int>(k);
  return -1;
}

std::string CsvTable::header_place() const { return path_ + ":" + std::to_string(header_line_); }

bool CsvTable::Next(std::vector<std::string>* fields, std::string* where) {
  std::string line;
  while (std::getline(in_, line)) {
    ++lineno_;
    if (IsBlankOrComment(line)) continue;
    *fields = SplitCsvLine(line);
    *where = path_ + ":" + std::to_string(lineno_);
    if (fields->size() != header_.size())
      throw Error(*where + ": expected " + std::to_string(header_.size()) + " fields, got " +
                  std::to_string(fields->size()));
    return true;
  }
  return false;
}

}  // namespace rabrl::io
