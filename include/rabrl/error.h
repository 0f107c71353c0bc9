#pragma once
// One exception type for every bad input or failed computation. Its message is one line that
// names the place (file, line, cell, weight vector) so the command line can print it unchanged.
#include <stdexcept>
#include <string>

namespace rabrl {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace rabrl
