#include "rabrl/prior.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rabrl/error.h"

namespace rabrl {

const char* PriorKindToString(PriorKind k) {
  switch (k) {
    case PriorKind::kUniform:
      return "uniform";
    case PriorKind::kDirichlet:
      return "dirichlet";
    case PriorKind::kFlat:
      return "flat";
  }
  return "?";
}

bool StringToPriorKind(const std::string& text, PriorKind* k) {
  for (auto v : {PriorKind::kUniform, PriorKind::kDirichlet, PriorKind::kFlat})
    if (text == PriorKindToString(v)) {
      *k = v;
      return true;
    }
  return false;
}

double LogSumExp(const std::vector<double>& x) {
  const double ninf = -std::numeric_limits<double>::infinity();
  double m = ninf;
  for (double v : x) m = std::max(m, v);
  if (m == ninf) return ninf;
  double s = 0.0;
  for (double v : x) s += std::exp(v - m);
  return m + std::log(s);
}

std::vector<double> LogPrior(const RewardSpace& space, PriorKind kind,
                             const std::vector<double>& alpha) {
  const long n = space.size();
  const double ninf = -std::numeric_limits<double>::infinity();
  std::vector<double> lp(n, 0.0);
  switch (kind) {
    case PriorKind::kFlat:
      std::fill(lp.begin(), lp.end(), -std::log(static_cast<double>(n)));
      return lp;
    case PriorKind::kUniform: {
      const long nonequal = n - space.num_values();
      if (nonequal <= 0)
        throw Error(
            "the uniform prior needs at least two features (every vector of a "
            "one-feature space has all weights equal)");
      for (long i = 0; i < n; ++i) {
        bool equal = true;
        for (int k = 1; k < space.dimension(); ++k) equal &= space.digit(i, k) == space.digit(i, 0);
        lp[i] = equal ? ninf : -std::log(static_cast<double>(nonequal));
      }
      return lp;
    }
    case PriorKind::kDirichlet: {
      if (static_cast<int>(alpha.size()) != space.dimension())
        throw Error("dirichlet prior: expected one alpha per feature (" +
                    std::to_string(space.dimension()) + "), got " + std::to_string(alpha.size()));
      for (int k = 0; k < space.dimension(); ++k)
        if (!(alpha[k] > 1.0) || !std::isfinite(alpha[k]))
          throw Error("dirichlet prior: alpha of '" + space.features()[k] +
                      "' must be a finite number > 1 (the paper's condition), got " +
                      std::to_string(alpha[k]));
      for (long i = 0; i < n; ++i) {
        const std::vector<double> w = space.vector(i);
        // log softmax(w)_k = w_k - log sum_j exp(w_j)
        const double lse = LogSumExp(w);
        double s = 0.0;
        for (int k = 0; k < space.dimension(); ++k) s += (alpha[k] - 1.0) * (w[k] - lse);
        lp[i] = s;
      }
      const double z = LogSumExp(lp);
      for (auto& v : lp) v -= z;
      return lp;
    }
  }
  return lp;
}

}  // namespace rabrl
