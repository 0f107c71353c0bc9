// The Python package's extension module rabrl._rabrl (docs/python.md): a thin adapter over the
// core library and its file formats. Arrays go out without copies where the docstrings say
// "view" (the array's base keeps the owning C++ object alive) or "owned" (a C++ result moved
// into the array); long calls release the GIL; rabrl::Error becomes ValueError with the
// message the command line prints.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rabrl/cost_distribution.h"
#include "rabrl/costmap.h"
#include "rabrl/demonstration.h"
#include "rabrl/error.h"
#include "rabrl/experiment.h"
#include "rabrl/feature_map.h"
#include "rabrl/io.h"
#include "rabrl/maxent_irl.h"
#include "rabrl/planner.h"
#include "rabrl/posterior.h"
#include "rabrl/robot_model.h"

namespace py = pybind11;
using namespace rabrl;

namespace {

// A numpy array that owns a moved-in std::vector (no copy).
template <class T>
py::array_t<T> Owned(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* p = new std::vector<T>(std::move(v));
  py::capsule owner(p, [](void* q) { delete static_cast<std::vector<T>*>(q); });
  return py::array_t<T>(shape, p->data(), owner);
}

// A read-only numpy view of memory owned by `base` (a Python object wrapping its C++ owner).
template <class T>
py::array_t<T> View(const T* data, std::vector<py::ssize_t> shape, py::handle base) {
  py::array_t<T> a(shape, data, base);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

template <class T>
py::array_t<T> Matrix(const std::vector<std::vector<T>>& rows, std::size_t cols) {
  std::vector<T> flat;
  flat.reserve(rows.size() * cols);
  for (const auto& r : rows) flat.insert(flat.end(), r.begin(), r.end());
  return Owned(std::move(flat),
               {static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(cols)});
}

// Weights given as {name: value} (every feature exactly once) or a sequence in feature order.
std::vector<double> WeightsOf(const FeatureMap& map, const py::object& w, const char* what) {
  std::vector<double> out(map.num_features(), NAN);
  if (py::isinstance<py::dict>(w)) {
    for (auto [k, v] : w.cast<py::dict>()) {
      const std::string name = k.cast<std::string>();
      const int f = map.feature_index(name);
      if (f < 0) throw Error(std::string(what) + ": the map has no feature '" + name + "'");
      out[f] = v.cast<double>();
    }
  } else {
    out = w.cast<std::vector<double>>();
    if (static_cast<int>(out.size()) != map.num_features())
      throw Error(std::string(what) + ": expected " + std::to_string(map.num_features()) +
                  " weights, got " + std::to_string(out.size()));
  }
  for (int f = 0; f < map.num_features(); ++f)
    if (std::isnan(out[f]))
      throw Error(std::string(what) + ": no value for feature '" + map.feature_names()[f] + "'");
  return out;
}

Cell CellOf(const FeatureMap& map, const std::pair<double, double>& p, bool world,
            const char* what) {
  if (world) {
    const auto c = map.world_to_cell(p.first, p.second);
    if (!c)
      throw Error(std::string(what) + " (" + std::to_string(p.first) + ", " +
                  std::to_string(p.second) + ") m is off the map");
    return *c;
  }
  const Cell c{static_cast<int>(p.first), static_cast<int>(p.second)};
  if (!map.contains(c.col, c.row) || c.col != p.first || c.row != p.second)
    throw Error(std::string(what) + " (col " + std::to_string(p.first) + ", row " +
                std::to_string(p.second) + ") is not a cell of the map");
  return c;
}

// A progress callback from Python, called with the GIL held; an exception it raises is kept
// and raised again once the computation is back in Python's thread.
struct Progress {
  py::object fn;
  std::shared_ptr<std::optional<py::error_already_set>> failed =
      std::make_shared<std::optional<py::error_already_set>>();
  std::function<void(std::size_t, std::size_t)> Callback() const {
    if (fn.is_none()) return {};
    auto f = fn;
    auto failed_ = failed;
    return [f, failed_](std::size_t done, std::size_t total) {
      py::gil_scoped_acquire gil;
      if (*failed_) return;
      try {
        f(done, total);
      } catch (py::error_already_set& e) {
        failed_->emplace(std::move(e));
      }
    };
  }
  void Rethrow() const {
    if (*failed) throw std::move(**failed);
  }
};

py::array_t<double> CostArray(Costmap&& cm) {
  return Owned(std::move(cm.cost), {cm.height, cm.width});
}

// V at every cell (+inf where the goal cannot be reached or the cell is an obstacle).
py::array_t<double> SoftValueArray(const RobotModel& model, const SoftValues& sv) {
  const FeatureMap& map = model.map();
  std::vector<double> v(map.num_cells(), INFINITY);
  for (int i = 0; i < map.num_cells(); ++i)
    if (!map.is_obstacle(i)) v[i] = sv.ValueAtNode(model.graph().node_of_cell[i]);
  return Owned(std::move(v), {map.height(), map.width()});
}

// A read-only view of one column of the posterior's table (the Posterior object is its base).
auto TableColumn(std::vector<double> Posterior::*column) {
  return [column](py::object self) {
    const std::vector<double>& v = self.cast<const Posterior&>().*column;
    return View(v.data(), {static_cast<py::ssize_t>(v.size())}, self);
  };
}

// The robot model at rationality tau: the cost field tau (kappa - r) is the weights tau w with
// base cost tau b (rationality.h).
struct TauModel {
  SolverOptions options;
  RobotModel model;
  std::vector<double> weights;  // tau w
  TauModel(const FeatureMap& map, const std::vector<double>& w, double tau, double base_cost)
      : options(Options(tau, base_cost)), model(map, options), weights(w) {
    for (double& x : weights) x *= tau;
  }
  static SolverOptions Options(double tau, double base_cost) {
    if (!(tau > 0.0) || !(base_cost > 0.0)) throw Error("tau and base_cost must be > 0");
    SolverOptions so;
    so.base_cost = tau * base_cost;
    return so;
  }
};

py::dict TauDict(const TauPosterior& t) {
  py::dict d;
  d["marginalised"] = t.marginalised;
  d["median"] = t.median;
  d["mean"] = t.mean;
  d["mode"] = t.mode;
  d["q05"] = t.q05;
  d["q95"] = t.q95;
  d["at_lower_end"] = t.at_lower_end;
  d["at_upper_end"] = t.at_upper_end;
  return d;
}

}  // namespace

PYBIND11_MODULE(_rabrl, m) {
  m.doc() =
      "rabrl: risk-averse Bayesian reward learning for navigation from demonstration "
      "(docs/python.md). Cells are (col, row) with row 0 the top row; world coordinates are "
      "metres with y up, as in the map files.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  // --- Maps -------------------------------------------------------------------------------
  py::class_<FeatureMap>(m, "FeatureMap",
                         "A semantic terrain grid: per cell its features, or an obstacle.")
      .def_property_readonly("width", &FeatureMap::width)
      .def_property_readonly("height", &FeatureMap::height)
      .def_property_readonly("resolution", &FeatureMap::resolution, "metres per cell")
      .def_property_readonly(
          "origin",
          [](const FeatureMap& f) {
            return py::make_tuple(f.origin().x, f.origin().y, f.origin().yaw);
          },
          "(x, y, yaw): world pose of the lower-left corner, metres and radians")
      .def_property_readonly("feature_names", &FeatureMap::feature_names)
      .def_property_readonly(
          "class_names",
          [](const FeatureMap& f) {
            std::vector<std::string> n;
            for (const auto& c : f.classes()) n.push_back(c.name);
            return n;
          },
          "a label map's classes (features and obstacle classes); empty for layers")
      .def(
          "labels",
          [](py::object self) {
            const auto& f = self.cast<const FeatureMap&>();
            if (!f.has_labels()) throw Error("labels: a map of feature layers has no labels");
            return View(f.labels().data(), {f.height(), f.width()}, self);
          },
          "class index per cell, (height, width) int32: a read-only view (no copy)")
      .def(
          "layer",
          [](py::object self, const std::string& name) {
            const auto& f = self.cast<const FeatureMap&>();
            const int k = f.feature_index(name);
            if (k < 0) throw Error("layer: the map has no feature '" + name + "'");
            return View(f.layer(k).data(), {f.height(), f.width()}, self);
          },
          py::arg("name"), "one feature's values, (height, width) float32: a read-only view")
      .def(
          "obstacles",
          [](py::object self) {
            const auto& f = self.cast<const FeatureMap&>();
            return View(f.obstacle_mask().data(), {f.height(), f.width()}, self);
          },
          "1 where the cell is an obstacle, (height, width) uint8: a read-only view")
      .def("seen", &FeaturesWithCells, "per feature: whether it has a free cell with a value")
      .def("world_to_cell",
           [](const FeatureMap& f, double x, double y) -> std::optional<std::pair<int, int>> {
             const auto c = f.world_to_cell(x, y);
             if (!c) return std::nullopt;
             return std::make_pair(c->col, c->row);
           })
      .def("cell_to_world",
           [](const FeatureMap& f, int col, int row) {
             const auto p = f.cell_to_world({col, row});
             return py::make_tuple(p[0], p[1]);
           })
      .def("__repr__", [](const FeatureMap& f) {
        return "<rabrl.FeatureMap " + std::to_string(f.width()) + " x " +
               std::to_string(f.height()) + " cells, " + std::to_string(f.num_features()) +
               " features>";
      });

  m.def("read_map", &io::ReadMap, py::arg("path"),
        "Reads a map YAML (label image with classes or a legend, or feature layers) or a MovingAI "
        ".map file.");
  m.def(
      "map_from_labels",
      [](py::array_t<int, py::array::c_style | py::array::forcecast> labels,
         const std::vector<std::string>& classes, const std::vector<std::string>& obstacles,
         double resolution, std::tuple<double, double, double> origin) {
        if (labels.ndim() != 2) throw Error("map_from_labels: labels must be (height, width)");
        std::vector<TerrainClass> tc;
        for (const auto& c : classes) {
          TerrainClass t;
          t.name = c;
          t.obstacle = std::find(obstacles.begin(), obstacles.end(), c) != obstacles.end();
          tc.push_back(t);
        }
        for (const auto& o : obstacles)
          if (std::find(classes.begin(), classes.end(), o) == classes.end())
            throw Error("map_from_labels: obstacle class '" + o + "' is not in classes");
        const int h = static_cast<int>(labels.shape(0)), w = static_cast<int>(labels.shape(1));
        std::vector<int> lab(labels.data(), labels.data() + labels.size());
        for (std::size_t i = 0; i < lab.size(); ++i)
          if (lab[i] < 0 || lab[i] >= static_cast<int>(tc.size()))
            throw Error("map_from_labels: label " + std::to_string(lab[i]) + " at (col " +
                        std::to_string(i % w) + ", row " + std::to_string(i / w) +
                        ") is not a class index");
        return FeatureMap::FromLabels(
            w, h, resolution, {std::get<0>(origin), std::get<1>(origin), std::get<2>(origin)},
            std::move(tc), std::move(lab));
      },
      py::arg("labels"), py::arg("classes"), py::arg("obstacles") = std::vector<std::string>{},
      py::arg("resolution") = 1.0, py::arg("origin") = std::make_tuple(0.0, 0.0, 0.0),
      "A label map from a (height, width) array of class indices into `classes` (row 0 the top "
      "row); the classes named in `obstacles` are obstacles, the others features.");
  m.def(
      "map_from_layers",
      [](py::array_t<float, py::array::c_style | py::array::forcecast> layers,
         const std::vector<std::string>& names, std::optional<py::array_t<bool>> obstacles,
         double resolution, std::tuple<double, double, double> origin) {
        if (layers.ndim() != 3 || static_cast<std::size_t>(layers.shape(0)) != names.size())
          throw Error(
              "map_from_layers: layers must be (features, height, width) with one name each");
        const int h = static_cast<int>(layers.shape(1)), w = static_cast<int>(layers.shape(2));
        FeatureMap f(w, h, resolution,
                     {std::get<0>(origin), std::get<1>(origin), std::get<2>(origin)}, names);
        const float* p = layers.data();
        for (std::size_t k = 0; k < names.size(); ++k)
          for (int i = 0; i < w * h; ++i) {
            const float v = p[k * w * h + i];
            if (!std::isfinite(v))
              throw Error("map_from_layers: layer '" + names[k] + "' is not finite at (col " +
                          std::to_string(i % w) + ", row " + std::to_string(i / w) + ")");
            f.set_feature(static_cast<int>(k), i, v);
          }
        if (obstacles) {
          auto o = obstacles->unchecked<2>();
          if (o.shape(0) != h || o.shape(1) != w)
            throw Error("map_from_layers: obstacles must be (height, width)");
          for (int r = 0; r < h; ++r)
            for (int c = 0; c < w; ++c) f.set_obstacle(r * w + c, o(r, c));
        }
        return f;
      },
      py::arg("layers"), py::arg("names"), py::arg("obstacles") = std::nullopt,
      py::arg("resolution") = 1.0, py::arg("origin") = std::make_tuple(0.0, 0.0, 0.0),
      "A map of feature layers from a (features, height, width) array; `obstacles` a "
      "(height, width) bool array.");

  // --- Demonstrations ---------------------------------------------------------------------
  py::class_<Demonstration>(m, "Demonstration", "A driven path as 8-connected cells.")
      .def_readonly("name", &Demonstration::name)
      .def_property_readonly(
          "cells",
          [](const Demonstration& d) {
            std::vector<int> out;
            for (int c : d.cells) {
              out.push_back(c);
            }
            return out;
          },
          "linear cell indices (row * width + col)")
      .def("__len__", [](const Demonstration& d) { return d.cells.size(); })
      .def("__repr__", [](const Demonstration& d) {
        return "<rabrl.Demonstration '" + d.name + "', " + std::to_string(d.cells.size()) +
               " cells>";
      });
  m.def("read_demonstrations", &io::ReadDemonstrations, py::arg("path"), py::arg("map"),
        "Demonstrations from a CSV (demo,x,y[,t] in world metres).");
  m.def(
      "demonstration",
      [](const FeatureMap& map, const std::string& name,
         py::array_t<double, py::array::c_style | py::array::forcecast> points, bool world) {
        if (points.ndim() != 2 || points.shape(1) != 2)
          throw Error("demonstration '" + name + "': points must be (n, 2)");
        auto p = points.unchecked<2>();
        if (world) {
          std::vector<Pose> poses;
          for (py::ssize_t k = 0; k < p.shape(0); ++k)
            poses.push_back({p(k, 0), p(k, 1), "points[" + std::to_string(k) + "]"});
          return MakeDemonstration(map, poses, name);
        }
        Demonstration d{name, {}};
        for (py::ssize_t k = 0; k < p.shape(0); ++k) {
          const Cell c = CellOf(map, {p(k, 0), p(k, 1)}, false, "demonstration cell");
          d.cells.push_back(map.index(c));
        }
        if (d.cells.size() < 2 || !IsValidPath(map, d.cells))
          throw Error("demonstration '" + name +
                      "': cells must be at least two distinct 8-neighbours in a row, free, "
                      "without cutting an obstacle corner");
        return d;
      },
      py::arg("map"), py::arg("name"), py::arg("points"), py::arg("world") = true,
      "A demonstration from (n, 2) points: world x, y in metres (rasterised between them, as "
      "the CSV reader does), or with world=False (col, row) cells that already form a path.");
  m.def(
      "demonstration_cells",
      [](const FeatureMap& map, const Demonstration& d) {
        std::vector<int> out;
        for (int c : d.cells) {
          out.push_back(map.cell(c).col);
          out.push_back(map.cell(c).row);
        }
        return Owned(std::move(out), {static_cast<py::ssize_t>(d.cells.size()), 2});
      },
      py::arg("map"), py::arg("demonstration"), "(n, 2) array of (col, row)");

  // --- Learning ---------------------------------------------------------------------------
  py::class_<Posterior>(m, "Posterior", "RABRL's posterior over the reward space.")
      .def_readonly("features", &Posterior::features)
      .def_readonly("seen", &Posterior::seen)
      .def_readonly("summed", &Posterior::summed,
                    "per feature: summed out of the table (unseen, space over max_vectors)")
      .def_property_readonly(
          "values",
          [](const Posterior& p) {
            return Owned(std::vector<double>(p.values),
                         {static_cast<py::ssize_t>(p.values.size())});
          },
          "W, ascending")
      .def_property_readonly(
          "marginals",
          [](const Posterior& p) {
            std::vector<std::vector<double>> rows;
            for (const auto& u : p.uncertainty) rows.push_back(u.marginal);
            return Matrix(rows, p.values.size());
          },
          "(features, |W|): each feature's posterior marginal over W")
      .def_property_readonly(
          "entropies",
          [](const Posterior& p) {
            std::vector<double> h;
            for (const auto& u : p.uncertainty) h.push_back(u.entropy);
            return Owned(std::move(h), {static_cast<py::ssize_t>(p.features.size())});
          },
          "normalised marginal entropies, 0..1")
      .def_property_readonly(
          "rules",
          [](const Posterior& p) {
            std::vector<std::string> r;
            for (const auto& u : p.uncertainty) r.push_back(u.rule);
            return r;
          },
          "'lowest' (H >= 1 - epsilon) or 'mean', per feature")
      .def_readonly("selected", &Posterior::selected, "the risk-averse weights")
      .def_readonly("map_vector", &Posterior::map_vector)
      .def_readonly("mean_vector", &Posterior::mean_vector)
      .def_property_readonly(
          "tau", [](const Posterior& p) { return TauDict(p.tau); },
          "the rationality tau's posterior (nats per unit of path cost)")
      .def_property_readonly(
          "vectors", [](const Posterior& p) { return Matrix(p.vectors, p.features.size()); },
          "(n, features): the table's vectors (summed features: placeholders)")
      .def_property_readonly("log_prior", TableColumn(&Posterior::log_prior),
                             "per table row: a read-only view")
      .def_property_readonly("log_likelihood", TableColumn(&Posterior::log_likelihood),
                             "per table row (NaN where the prior is zero, -inf where the class "
                             "was bounded away before any solve): a read-only view")
      .def_property_readonly("log_posterior", TableColumn(&Posterior::log_posterior),
                             "per table row: a read-only view")
      .def_property_readonly("posterior", TableColumn(&Posterior::posterior),
                             "per table row: a read-only view")
      .def_readonly("distinct_vectors", &Posterior::distinct_vectors)
      .def_readonly("solves", &Posterior::solves)
      .def_readonly("sweeps", &Posterior::sweeps)
      .def_readonly("corridor_solves", &Posterior::corridor_solves)
      .def_readonly("map_sweeps", &Posterior::map_sweeps)
      .def_readonly("tau_evaluations", &Posterior::tau_evaluations)
      .def_readonly("pruned_classes", &Posterior::pruned_classes)
      .def_readonly("never_solved_classes", &Posterior::never_solved_classes)
      .def_readonly("seconds", &Posterior::seconds_total)
      .def("report", &Posterior::FullReport, "what `rabrl learn` prints")
      .def("brief_report", &Posterior::BriefReport)
      .def("__repr__", &Posterior::BriefReport);

  py::class_<MaxEntIrlResult>(m, "MaxEntResult", "MaxEnt IRL's fit (the paper's baseline).")
      .def_readonly("weights", &MaxEntIrlResult::weights)
      .def_readonly("tau", &MaxEntIrlResult::tau)
      .def_property_readonly("iterations",
                             [](const MaxEntIrlResult& r) { return r.summary.iterations; })
      .def_property_readonly("log_likelihood",
                             [](const MaxEntIrlResult& r) { return r.summary.log_likelihood; })
      .def_property_readonly("gradient_norm",
                             [](const MaxEntIrlResult& r) { return r.summary.gradient_norm; })
      .def_property_readonly("converged",
                             [](const MaxEntIrlResult& r) { return r.summary.converged; })
      .def_property_readonly("termination",
                             [](const MaxEntIrlResult& r) { return r.summary.termination; })
      .def("report", [](const MaxEntIrlResult& r) { return r.summary.FullReport(); })
      .def("__repr__", [](const MaxEntIrlResult& r) { return r.summary.BriefReport(); });

  m.def(
      "learn",
      [](const FeatureMap& full, const std::vector<Demonstration>& demos, const std::string& method,
         const std::string& prior, py::object alpha, std::vector<double> values,
         const std::string& likelihood, double beta, double epsilon, const std::string& gauge,
         double tau_min, double tau_max, std::optional<double> tau, double max_vectors,
         double base_cost, int threads, py::object progress, py::object init, double l2,
         int iterations, std::optional<std::vector<std::string>> features,
         const std::string& sweep_order, int max_orders, double corridor_stretch) -> py::object {
        // features: select and order the map's features (`rabrl learn --features`).
        const FeatureMap selected = features ? SelectFeatures(full, *features) : FeatureMap{};
        const FeatureMap& map = features ? selected : full;
        SolverOptions so;
        so.base_cost = base_cost;
        if (!StringToSweepOrder(sweep_order, method == "maxent", &so.sweep_order))
          throw Error("sweep_order must be geometric, cost, soft or auto, got '" + sweep_order +
                      "'");
        so.max_orders = max_orders;  // ranges as the command line's: SolverOptions::Validate
        so.corridor_stretch = corridor_stretch;
        std::string err;
        if (!so.Validate(&err)) throw Error(err);
        RationalityOptions ro;
        ro.tau_min = tau ? *tau : tau_min;
        ro.tau_max = tau ? *tau : tau_max;
        if (!ro.Validate(base_cost, &err)) throw Error("tau_min/tau_max/tau: " + err);
        if (method == "maxent") {
          MaxEntIrlOptions mo;
          mo.max_iterations = iterations;
          mo.l2 = l2;
          mo.threads = threads;
          mo.learn_tau = !ro.fixed();
          mo.tau_min = ro.tau_min;
          mo.tau_max = ro.tau_max;
          mo.initial_tau = ro.tau_min;
          if (!init.is_none()) mo.initial_weights = WeightsOf(map, init, "init");
          MaxEntIrlResult r;
          {
            py::gil_scoped_release nogil;
            const RobotModel model(map, so);
            r = FitMaxEntIrl(model, demos, mo);
          }
          return py::cast(std::move(r));
        }
        if (method != "rabrl")
          throw Error("method must be 'rabrl' or 'maxent', got '" + method + "'");
        PosteriorOptions po;
        po.values = std::move(values);
        if (!StringToPriorKind(prior, &po.prior))
          throw Error("prior must be uniform, dirichlet or flat, got '" + prior + "'");
        if (!StringToLikelihoodKind(likelihood, &po.likelihood))
          throw Error("likelihood must be maxent or paper, got '" + likelihood + "'");
        if (po.prior == PriorKind::kDirichlet) {
          if (alpha.is_none()) throw Error("prior 'dirichlet' needs alpha");
          po.alpha = WeightsOf(map, alpha, "alpha");
        }
        po.beta = beta;
        po.epsilon = epsilon;
        po.max_vectors = max_vectors;
        po.threads = threads;
        po.rationality = ro;
        if (gauge != "auto") {
          Gauge g;
          if (!StringToGauge(gauge, &g))
            throw Error("gauge must be auto, seen-max or none, got '" + gauge + "'");
          po.gauge = g;
        }
        if (!po.Validate(&err)) throw Error(err);
        Progress pr{progress};
        Posterior p;
        {
          py::gil_scoped_release nogil;
          const RobotModel model(map, so);
          p = ComputePosterior(model, demos, po, pr.Callback());
        }
        pr.Rethrow();
        return py::cast(std::move(p));
      },
      py::arg("map"), py::arg("demos"), py::arg("method") = "rabrl", py::arg("prior") = "uniform",
      py::arg("alpha") = py::none(), py::arg("values") = std::vector<double>{-2, -1, 0, 1},
      py::arg("likelihood") = "maxent", py::arg("beta") = 0.3, py::arg("epsilon") = 0.01,
      py::arg("gauge") = "auto", py::arg("tau_min") = 1.0, py::arg("tau_max") = 64.0,
      py::arg("tau") = std::nullopt, py::arg("max_vectors") = 1e6, py::arg("base_cost") = 2.0,
      py::arg("threads") = 0, py::arg("progress") = py::none(), py::arg("init") = py::none(),
      py::arg("l2") = 0.0, py::arg("iterations") = 200, py::arg("features") = std::nullopt,
      py::arg("sweep_order") = "auto", py::arg("max_orders") = SolverOptions{}.max_orders,
      py::arg("corridor_stretch") = SolverOptions{}.corridor_stretch,
      "`rabrl learn`: method 'rabrl' returns a Posterior, 'maxent' a MaxEntResult. Every option "
      "of the command line (docs/cli.md); alpha and init as {feature: value}. progress(done, "
      "total) is called from the computation (with the GIL) as solves finish.");

  // --- Costmaps, planning, the robot model ------------------------------------------------
  m.def(
      "costmap",
      [](const FeatureMap& map, py::object weights, double base_cost,
         const std::vector<std::string>& uncertain, const std::string& policy,
         double footprint_radius) {
        const auto w = WeightsOf(map, weights, "weights");
        Costmap cm = MakeCostmap(map, w, base_cost);
        UncertainPolicy p;
        std::string err;
        if (!ParseUncertainPolicy(policy, &p, &err)) throw Error("policy: " + err);
        std::vector<bool> flags(map.num_features(), false);
        for (const auto& name : uncertain) {
          const int k = map.feature_index(name);
          if (k < 0) throw Error("uncertain: the map has no feature '" + name + "'");
          flags[k] = true;
        }
        ApplyUncertainPolicy(map, flags, p, &cm);
        if (footprint_radius != 0.0) cm = FootprintCostmap(cm, footprint_radius);
        return CostArray(std::move(cm));
      },
      py::arg("map"), py::arg("weights"), py::arg("base_cost") = 2.0,
      py::arg("uncertain") = std::vector<std::string>{}, py::arg("policy") = "lowest",
      py::arg("footprint_radius") = 0.0,
      "(height, width) float64 costs per cell length, r_max - w.phi + b, inf at obstacles "
      "(owned: the C++ costmap's buffer, no copy). `uncertain` names features (e.g. those of "
      "a Posterior whose rule is 'lowest') and `policy` what they become: 'lowest' (as the "
      "weights make them), 'lethal' (obstacles) or 'inflate:K' (costs times K). "
      "footprint_radius (metres): each cell costs the worst terrain under a circular robot "
      "(`costmap --footprint-radius`).");
  m.def(
      "risk_costmap",
      [](const FeatureMap& map, const Posterior& post, const std::string& risk, double base_cost) {
        RiskSpec spec;
        std::string err;
        if (!ParseRiskSpec(risk, &spec, &err)) throw Error("risk: " + err);
        if (std::find(post.summed.begin(), post.summed.end(), true) != post.summed.end())
          throw Error(
              "risk_costmap: the posterior sums unseen classes out (learn with a larger "
              "max_vectors)");
        if (post.features != map.feature_names())
          throw Error("risk_costmap: the posterior's features differ from the map's");
        Costmap cm;
        {
          py::gil_scoped_release nogil;
          cm = PosteriorRiskCostmap(map, post.vectors, post.posterior, spec, base_cost);
        }
        return CostArray(std::move(cm));
      },
      py::arg("map"), py::arg("posterior"), py::arg("risk") = "cvar:0.9",
      py::arg("base_cost") = 2.0,
      "`costmap --risk`: each cell's cost distribution under the posterior reduced by 'mean', "
      "'var:A', 'cvar:A', 'mean-std:K' or 'worst', (height, width) float64, inf at obstacles.");
  m.def(
      "plan",
      [](const FeatureMap& map,
         py::array_t<double, py::array::c_style | py::array::forcecast> costs,
         std::pair<double, double> start, std::pair<double, double> goal, bool world) {
        if (costs.ndim() != 2 || costs.shape(0) != map.height() || costs.shape(1) != map.width())
          throw Error("plan: costs must be (height, width) of the map");
        Costmap cm;
        cm.width = map.width();
        cm.height = map.height();
        cm.resolution = map.resolution();
        cm.origin = map.origin();
        cm.cost.assign(costs.data(), costs.data() + costs.size());
        for (std::size_t i = 0; i < cm.cost.size(); ++i)
          if (std::isnan(cm.cost[i]) || cm.cost[i] <= 0.0)
            throw Error("plan: cost at (col " + std::to_string(i % cm.width) + ", row " +
                        std::to_string(i / cm.width) + ") must be > 0 (inf: an obstacle)");
        const Cell s = CellOf(map, start, world, "start"), g = CellOf(map, goal, world, "goal");
        PlanResult r;
        {
          py::gil_scoped_release nogil;
          r = PlanPath(cm, s, g);
        }
        std::vector<int> cells;
        std::vector<double> xy;
        for (int c : r.cells) {
          cells.push_back(map.cell(c).col);
          cells.push_back(map.cell(c).row);
          const auto p = map.cell_to_world(map.cell(c));
          xy.push_back(p[0]);
          xy.push_back(p[1]);
        }
        const py::ssize_t n = static_cast<py::ssize_t>(r.cells.size());
        py::dict d;
        d["cost"] = PathCost(cm, r.cells);
        d["length_m"] = r.length;
        d["expansions"] = r.expansions;
        d["cells"] = Owned(std::move(cells), {n, 2});
        d["xy"] = Owned(std::move(xy), {n, 2});
        return d;
      },
      py::arg("map"), py::arg("costs"), py::arg("start"), py::arg("goal"), py::arg("world") = true,
      "A* on a (height, width) cost array: start and goal as world (x, y) metres, or (col, row) "
      "with world=False. Returns {cells (n, 2) col,row; xy (n, 2) metres; cost (the model's "
      "C(xi), costmap units); length_m; expansions}.");
  m.def(
      "likelihood",
      [](const FeatureMap& map, const std::vector<Demonstration>& demos, py::object weights,
         double tau, double base_cost, double beta) {
        const auto w = WeightsOf(map, weights, "weights");
        if (!(tau > 0.0) || !(base_cost > 0.0))
          throw Error("likelihood: tau and base_cost must be > 0");
        std::vector<DemoEvaluation> ev;
        {
          py::gil_scoped_release nogil;
          const TauModel t(map, w, tau, base_cost);
          // One solve per goal, its drives evaluated together (their flows in lanes), as the
          // command line does.
          ev.resize(demos.size());
          for (const std::vector<int>& which : DemonstrationsByGoal(demos)) {
            std::vector<const Demonstration*> group;
            for (int j : which) group.push_back(&demos[j]);
            std::vector<DemoEvaluation> g =
                t.model.Evaluate(t.model.Solve(t.weights, demos[which[0]].goal()), group);
            for (std::size_t c = 0; c < which.size(); ++c) ev[which[c]] = std::move(g[c]);
          }
        }
        py::list per;
        double total = 0.0;
        for (std::size_t k = 0; k < demos.size(); ++k) {
          py::dict d;
          d["demo"] = demos[k].name;
          d["log_likelihood"] = ev[k].log_likelihood;
          d["log_partition"] = ev[k].log_partition;
          d["path_cost"] = ev[k].cost;
          d["feature_counts"] = Owned(std::move(ev[k].feature_counts), {map.num_features()});
          d["expected_feature_counts"] =
              Owned(std::move(ev[k].expected_feature_counts), {map.num_features()});
          d["gradient_wrt_tau_w"] = Owned(std::move(ev[k].gradient), {map.num_features()});
          total += ev[k].log_likelihood;
          per.append(d);
        }
        py::dict out;
        out["demonstrations"] = per;
        out["sum_log_likelihood"] = total;
        out["total"] = beta * total;
        return out;
      },
      py::arg("map"), py::arg("demos"), py::arg("weights"), py::arg("tau") = 1.0,
      py::arg("base_cost") = 2.0, py::arg("beta") = 1.0,
      "`rabrl likelihood`: per demonstration log P(xi | w, tau) and log Z (nats), path_cost "
      "(tau C_w), feature_counts, expected_feature_counts and the gradient with respect to tau w "
      "(one solve per goal; the flows of a goal's drives swept together where their corridors "
      "coincide).");
  m.def(
      "soft_values",
      [](const FeatureMap& map, py::object weights, std::pair<double, double> goal, double tau,
         double base_cost, bool world) {
        const auto w = WeightsOf(map, weights, "weights");
        const Cell g = CellOf(map, goal, world, "goal");
        py::gil_scoped_release nogil;
        const TauModel t(map, w, tau, base_cost);
        const SoftValues sv = t.model.Solve(t.weights, map.index(g));
        py::gil_scoped_acquire gil;
        return SoftValueArray(t.model, sv);
      },
      py::arg("map"), py::arg("weights"), py::arg("goal"), py::arg("tau") = 1.0,
      py::arg("base_cost") = 2.0, py::arg("world") = true,
      "V(s) toward the goal, (height, width) float64 in nats: -log Z(s, goal); inf where the goal "
      "cannot be reached and at obstacles.");
  m.def(
      "expected_visits",
      [](const FeatureMap& map, py::object weights, std::pair<double, double> start,
         std::pair<double, double> goal, double tau, double base_cost, bool world) {
        const auto w = WeightsOf(map, weights, "weights");
        const Cell s = CellOf(map, start, world, "start"), g = CellOf(map, goal, world, "goal");
        std::vector<double> out(map.num_cells(), 0.0);
        {
          py::gil_scoped_release nogil;
          const TauModel t(map, w, tau, base_cost);
          const SoftValues sv = t.model.Solve(t.weights, map.index(g));
          const Visitation vis = t.model.ExpectedVisits(sv, map.index(s));
          for (int p = 0; p < sv.order->size(); ++p)
            out[t.model.graph().cell_of_node[sv.order->node_of_pos[p]]] = vis.visits[p];
        }
        return Owned(std::move(out), {map.height(), map.width()});
      },
      py::arg("map"), py::arg("weights"), py::arg("start"), py::arg("goal"), py::arg("tau") = 1.0,
      py::arg("base_cost") = 2.0, py::arg("world") = true,
      "Expected visits of every cell by the robot model's paths from start to goal, "
      "(height, width) float64 (the goal absorbs: 0 there).");

  // --- The paper's experiment -------------------------------------------------------------
  m.def(
      "reproduce",
      [](const std::string& world, std::uint64_t seed, int runs, double beta, double epsilon,
         int threads) {
        ExperimentOptions o;
        o.world = world;
        o.seed = seed;
        o.runs = runs;
        o.beta = beta;
        o.epsilon = epsilon;
        o.threads = threads;
        std::string err;
        if (!o.Validate(&err)) throw Error(err);
        ExperimentResult r;
        {
          py::gil_scoped_release nogil;
          r = RunExperiment(o);
        }
        py::list models;
        for (const auto& mo : r.models) {
          py::dict d;
          d["name"] = mo.name;
          d["key"] = mo.key;
          d["weights"] = mo.weights;
          if (mo.bayesian) {
            std::vector<double> h;
            for (const auto& u : mo.posterior.uncertainty) h.push_back(u.entropy);
            d["entropies"] = h;
            d["tau"] = TauDict(mo.posterior.tau);
          } else {
            d["tau"] = mo.tau;
          }
          models.append(d);
        }
        py::list rs;
        for (const auto& x : r.runs)
          rs.append(py::dict(py::arg("scenario") = x.scenario, py::arg("model") = x.model,
                             py::arg("run") = x.run, py::arg("risk") = x.risk,
                             py::arg("length_m") = x.length));
        const Findings f = r.FindPattern();
        py::dict pattern;
        pattern["danger_highest_entropy"] = f.danger_highest_entropy;
        pattern["uniform_danger_lowest"] = f.uniform_danger_lowest;
        pattern["maxent_danger_at_initial"] = f.maxent_danger_at_initial;
        pattern["risk_at_most_maxent"] = f.risk_at_most_maxent;
        pattern["zero_risk_scenarios"] = f.zero_risk_scenarios;
        py::dict out;
        out["features"] = r.observed_training.feature_names();
        out["danger"] = r.world.danger;
        out["models"] = models;
        out["runs"] = rs;
        out["pattern"] = pattern;
        return out;
      },
      py::arg("world") = "village", py::arg("seed") = 1, py::arg("runs") = 5, py::arg("beta") = 0.3,
      py::arg("epsilon") = 0.01, py::arg("threads") = 0,
      "The paper's experiment (`rabrl reproduce`, numbers only): models (weights, entropies, "
      "tau), every run's risk and length, and the paper's pattern as findings.");
}
