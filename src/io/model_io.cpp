#include <algorithm>
#include <sstream>

#include "rabrl/error.h"
#include "rabrl/io.h"

namespace rabrl::io {

ModelWeights ReadModelWeights(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadText(path));
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(path + ": malformed JSON (byte " + std::to_string(e.byte) + ")");
  } catch (const nlohmann::json::out_of_range&) {
    throw Error(path + ": a number out of a double's range (such as 1e309)");
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": malformed JSON (" + std::string(e.what()).substr(0, 120) + ")");
  }
  ModelWeights m;
  try {
    m.features = j.at("features").get<std::vector<std::string>>();
    m.weights = j.at("weights").get<std::vector<double>>();
    if (j.contains("settings") && j["settings"].contains("base_cost"))
      m.base_cost = j["settings"]["base_cost"].get<double>();
    if (j.contains("per_feature"))
      for (const auto& f : m.features)
        if (j["per_feature"].contains(f) && j["per_feature"][f].value("rule", "") == "lowest")
          m.uncertain.push_back(f);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": expected 'features' and 'weights' arrays (" + e.what() + ")");
  }
  if (m.features.size() != m.weights.size())
    throw Error(path + ": 'features' and 'weights' differ in length");
  for (double w : m.weights)
    if (!std::isfinite(w)) throw Error(path + ": a weight is not finite");
  return m;
}

std::vector<double> ReadModelEntropies(const std::string& path,
                                       const std::vector<std::string>& features) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadText(path));
  } catch (const nlohmann::json::exception&) {
    throw Error(path + ": malformed JSON");
  }
  std::vector<double> out;
  for (const auto& f : features) {
    if (!j.contains("per_feature") || !j["per_feature"].contains(f) ||
        !j["per_feature"][f].contains("entropy") || !j["per_feature"][f]["entropy"].is_number())
      throw Error(path + ": no entropy for feature '" + f +
                  "' (a RABRL model from `rabrl learn --method rabrl` has one per feature)");
    out.push_back(j["per_feature"][f]["entropy"].get<double>());
  }
  return out;
}

std::vector<double> WeightsForMap(const ModelWeights& model, const FeatureMap& map,
                                  const std::string& model_path) {
  std::vector<double> w(map.num_features());
  for (int f = 0; f < map.num_features(); ++f) {
    std::size_t k = 0;
    while (k < model.features.size() && model.features[k] != map.feature_names()[f]) ++k;
    if (k == model.features.size())
      throw Error(model_path + ": the model has no weight for the map's feature '" +
                  map.feature_names()[f] + "'");
    w[f] = model.weights[k];
  }
  return w;
}

PosteriorTable ReadPosteriorTable(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": empty file");
  auto split = [](const std::string& l) {
    std::vector<std::string> out;
    std::stringstream ss(l);
    for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
    if (!l.empty() && l.back() == ',') out.emplace_back();
    return out;
  };
  const auto header = split(line);
  const std::vector<std::string> tail = {"log_prior", "log_likelihood", "log_posterior",
                                         "posterior"};
  if (header.size() < 5 || !std::equal(tail.begin(), tail.end(), header.end() - 4))
    throw Error(path + ":1: expected the weight columns then " +
                "log_prior,log_likelihood,log_posterior,posterior");
  PosteriorTable t;
  t.features.assign(header.begin(), header.end() - 4);
  const std::size_t D = t.features.size();
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const auto f = split(line);
    const std::string at = path + ":" + std::to_string(lineno);
    if (f.size() != D + 4) throw Error(at + ": expected " + std::to_string(D + 4) + " fields");
    std::vector<double> w(D);
    for (std::size_t k = 0; k < D; ++k) w[k] = ParseNumber(f[k], at);
    const double p = ParseNumber(f[D + 3], at);
    if (p < 0.0 || p > 1.0) throw Error(at + ": posterior " + f[D + 3] + " is not in [0, 1]");
    t.vectors.push_back(std::move(w));
    t.posterior.push_back(p);
  }
  if (t.vectors.empty()) throw Error(path + ": no vectors");
  return t;
}

}  // namespace rabrl::io
