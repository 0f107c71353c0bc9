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

}  // namespace rabrl::io
