#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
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

}  // namespace rabrl::io
