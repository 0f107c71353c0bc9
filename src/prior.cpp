#include "rabrl/prior.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rabrl/error.h"
#include "rabrl/unseen_sum.h"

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
  // Unseen features summed out: the seen block's prior, each vector's mass over W^U (exact).
  if (space.sums_unseen()) return UnseenSum(space, kind, alpha).LogBlockPrior();
  const long n = space.size();
  const double ninf = -std::numeric_limits<double>::infinity();
  std::vector<double> lp(n, 0.0);
  switch (kind) {
    case PriorKind::kFlat:
      std::fill(lp.begin(), lp.end(), -std::log(static_cast<double>(n)));
      return lp;
    case PriorKind::kUniform: {
      // Eq. 11 excludes the vectors whose weights are all equal. Under the gauge seen-max the
      // rule applies to the seen block (unseen weights never change the training costs): with
      // two or more seen features, those whose seen weights are all equal (all at max W, a
      // flat training costmap) are excluded; with one seen feature nothing is. The unseen block
      // is a product factor, so an unseen feature's prior marginal stays exactly uniform.
      const bool gauged = space.gauge() == Gauge::kSeenMax;
      std::vector<int> block;
      for (int k = 0; k < space.dimension(); ++k)
        if (!gauged || space.seen()[k]) block.push_back(k);
      if (!gauged && space.dimension() < 2)
        throw Error(
            "the uniform prior needs at least two features (every vector of a "
            "one-feature space has all weights equal)");
      std::vector<bool> excluded(n, false);
      long kept = 0;
      for (long i = 0; i < n; ++i) {
        bool equal = block.size() >= 2;
        for (std::size_t j = 1; j < block.size() && equal; ++j)
          equal = space.digit(i, block[j]) == space.digit(i, block[0]);
        excluded[i] = equal;
        kept += !equal;
      }
      if (kept == 0) throw Error("the uniform prior excludes every vector of this space");
      for (long i = 0; i < n; ++i)
        lp[i] = excluded[i] ? ninf : -std::log(static_cast<double>(kept));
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
