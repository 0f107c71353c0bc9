#pragma once
#include <functional>
#include <string>
#include <vector>

#include "rabrl/feature_map.h"

namespace rabrl::test {

// A label map from rows of characters: '.' asphalt, 'g' grass, 'm' mud, '#' building
// (obstacle). Features: grass, mud, asphalt (the paper's order). Resolution 1, origin 0.
FeatureMap CharMap(const std::vector<std::string>& rows, double resolution = 1.0);
// The message of the rabrl::Error that f throws, or "" when it throws none.
std::string ErrorOf(const std::function<void()>& f);
// A fresh empty temporary directory.
std::string TempDir(const std::string& name);
// Runs a shell command, returns its exit status; stdout+stderr into *output.
int Run(const std::string& command, std::string* output = nullptr);

}  // namespace rabrl::test
