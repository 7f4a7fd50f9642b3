#include "app/sim/compare.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation_point_to_plane.h>
#include <pcl/registration/warp_point_rigid_3d.h>
#include <pcl/search/kdtree.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "app/report/plot.hpp"
#include "app/report/report.hpp"
#include "app/sim/simulation.hpp"
#include "app/sim/vision_seed.hpp"
#include "registration/error.hpp"
#include "registration/cost.hpp"
#include "registration/registration.hpp"

namespace sram::app {
namespace {

using Clock = std::chrono::steady_clock;
using CloudXYZ = pcl::PointCloud<pcl::PointXYZ>;
using CloudNormal = pcl::PointCloud<pcl::PointNormal>;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

Mat2 rotation(double theta) { return Eigen::Rotation2Dd(theta).toRotationMatrix(); }

// Samples of a CCW outline every <= spacing mm with their outward unit normals (part on the left).
void sample_outline(const Loop& loop, double spacing, std::vector<Vec2>* points, std::vector<Vec2>* normals) {
  for (const Primitive& p : loop) {
    const int k = std::max(1, static_cast<int>(std::ceil(length(p) / spacing)));
    for (int j = 0; j < k; ++j) {
      const double s = (j + 0.5) / k;
      const Vec2 t = tangent_at(p, s);
      points->push_back(point_at(p, s));
      normals->push_back(Vec2(t.y(), -t.x()));
    }
  }
}

pcl::PointNormal point_normal(const Vec2& p, const Vec2& n) {
  pcl::PointNormal q;
  q.x = static_cast<float>(p.x());
  q.y = static_cast<float>(p.y());
  q.z = 0.0f;
  q.normal_x = static_cast<float>(n.x());
  q.normal_y = static_cast<float>(n.y());
  q.normal_z = 0.0f;
  q.curvature = 0.0f;
  return q;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

const std::vector<std::string>& method_names() {
  static const std::vector<std::string> names{"sram",         "icp_p2p",     "icp_p2l",
                                              "seed",         "icp_p2p_true_r", "icp_p2l_true_r",
                                              "gicp_true_r",  "icp_p2p_r002", "gicp_r002"};
  return names;
}

const MethodStats* find_method(const CoverageResult& c, const std::string& name) {
  for (const MethodStats& m : c.methods)
    if (m.method == name) return &m;
  return nullptr;
}

}  // namespace

Eigen::Matrix4f icp_transform_from_rho(const Vec4& rho) {
  // The part moved x -> R x + d; ICP maps the moved contacts back: x -> R^T x - R^T d.
  const Mat2 Rt = rotation(rho[kTheta]).transpose();
  const Vec2 t = -Rt * rho.head<2>();
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  T.topLeftCorner<2, 2>() = Rt.cast<float>();
  T.block<2, 1>(0, 3) = t.cast<float>();
  return T;
}

Vec4 rho_from_icp_transform(const Eigen::Matrix4f& T) {
  const Mat2 Rt = T.topLeftCorner<2, 2>().cast<double>();
  const Vec2 t = T.block<2, 1>(0, 3).cast<double>();
  // Rt = R^T: theta from R = Rt^T; d = -R t.
  const double theta = std::atan2(Rt(0, 1), Rt(0, 0));
  const Vec2 d = -rotation(theta) * t;
  return Vec4(d.x(), d.y(), theta, 0.0);
}

std::vector<Vec2> nominal_contact_points(const std::vector<Observation>& obs, const ToolModel& tool) {
  std::vector<Vec2> out;
  out.reserve(obs.size());
  for (const Observation& o : obs) out.push_back(o.p_t + (tool.radius_mm - tool.deflection_mm(o.force_N)) * o.u_n);
  return out;
}

struct IcpBaseline::Impl {
  CloudXYZ::Ptr target_xyz{new CloudXYZ};
  CloudNormal::Ptr target_normal{new CloudNormal};
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree_xyz{new pcl::search::KdTree<pcl::PointXYZ>};
  pcl::search::KdTree<pcl::PointNormal>::Ptr tree_normal{new pcl::search::KdTree<pcl::PointNormal>};
};

IcpBaseline::IcpBaseline(const Loop& nominal, IcpConfig config) : impl_(new Impl), config_(std::move(config)) {
  if (nominal.empty()) throw InputError(located("icp", 0, "empty nominal outline"));
  if (!(config_.target_spacing_mm > 0.0)) throw InputError(located("icp", 0, "target spacing must be > 0 mm"));
  if (config_.max_correspondence_mm.empty() || config_.max_iterations < 1)
    throw InputError(located("icp", 0, "needs at least one stage of at least one iteration"));
  std::vector<Vec2> points, normals;
  sample_outline(nominal, config_.target_spacing_mm, &points, &normals);
  for (size_t i = 0; i < points.size(); ++i) {
    impl_->target_xyz->push_back(pcl::PointXYZ(float(points[i].x()), float(points[i].y()), 0.0f));
    impl_->target_normal->push_back(point_normal(points[i], normals[i]));
  }
  impl_->tree_xyz->setInputCloud(impl_->target_xyz);
  impl_->tree_normal->setInputCloud(impl_->target_normal);
}

IcpBaseline::~IcpBaseline() = default;

namespace {

// Runs the stages of decreasing correspondence distance on one PCL registration object.
template <typename Icp, typename Cloud>
IcpResult run_stages(Icp& icp, const Cloud& source, const Vec4& rho_init, const IcpConfig& config) {
  icp.setInputSource(source);
  icp.setMaximumIterations(config.max_iterations);
  icp.setTransformationEpsilon(config.transformation_epsilon);
  Eigen::Matrix4f T = icp_transform_from_rho(rho_init);
  IcpResult result;
  typename Cloud::element_type aligned;
  for (double d : config.max_correspondence_mm) {
    icp.setMaxCorrespondenceDistance(d);
    icp.align(aligned, T);
    if (!icp.getFinalTransformation().allFinite()) break;  // keep the last finite estimate
    T = icp.getFinalTransformation();
    result.converged = icp.hasConverged();
  }
  result.rho = rho_from_icp_transform(T);
  return result;
}

}  // namespace

IcpResult IcpBaseline::align(const std::vector<Vec2>& points, const std::vector<Vec2>& normals,
                             const Vec4& rho_init, IcpKind kind) const {
  if (points.size() < 3) throw InputError(located("icp", 0, "needs at least 3 contact points"));
  if (kind == IcpKind::PointToPoint) {
    CloudXYZ::Ptr source(new CloudXYZ);
    for (const Vec2& p : points) source->push_back(pcl::PointXYZ(float(p.x()), float(p.y()), 0.0f));
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    icp.setInputTarget(impl_->target_xyz);
    icp.setSearchMethodTarget(impl_->tree_xyz, true);  // built once in the constructor
    return run_stages(icp, source, rho_init, config_);
  }
  if (kind == IcpKind::Generalized) {
    CloudXYZ::Ptr source(new CloudXYZ);
    for (const Vec2& p : points) source->push_back(pcl::PointXYZ(float(p.x()), float(p.y()), 0.0f));
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
    gicp.setInputTarget(impl_->target_xyz);
    gicp.setSearchMethodTarget(impl_->tree_xyz, true);
    return run_stages(gicp, source, rho_init, config_);
  }
  if (normals.size() != points.size()) throw InputError(located("icp", 0, "one normal per point is required"));
  CloudNormal::Ptr source(new CloudNormal);
  for (size_t i = 0; i < points.size(); ++i) source->push_back(point_normal(points[i], normals[i]));
  pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
  using Estimation = pcl::registration::TransformationEstimationPointToPlane<pcl::PointNormal, pcl::PointNormal>;
  using Warp = pcl::registration::WarpPointRigid3D<pcl::PointNormal, pcl::PointNormal>;
  auto estimation = pcl::make_shared<Estimation>();
  estimation->setWarpFunction(pcl::make_shared<Warp>());  // planar: tx, ty, rotation about z
  icp.setTransformationEstimation(estimation);
  icp.setInputTarget(impl_->target_normal);
  icp.setSearchMethodTarget(impl_->tree_normal, true);
  return run_stages(icp, source, rho_init, config_);
}

double edge_error_mm(const Loop& nominal, const Vec4& rho_est, double radius_nominal_mm, const CadModel& truth,
                     double radius_true_mm, double spacing_mm) {
  std::vector<Vec2> points, normals;
  sample_outline(nominal, spacing_mm, &points, &normals);
  const Mat2 R = rotation(rho_est[kTheta]);
  const double r = radius_nominal_mm + rho_est[kDr];
  double sum = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    const Vec2 q = R * (points[i] + r * normals[i]) + rho_est.head<2>();
    const ClosestPoint cp = truth.closest_point(q);
    const double signed_distance = contains(truth.contour(), q) ? -cp.distance : cp.distance;
    const double e = signed_distance - radius_true_mm;
    sum += e * e;
  }
  return points.empty() ? 0.0 : std::sqrt(sum / points.size());
}

CompareReport run_compare(const Scenario& s, const Part& part, const CompareOptions& options) {
  if (options.runs < 1) throw InputError("compare: --runs must be at least 1, got " + std::to_string(options.runs));
  if (options.coverages.empty()) throw InputError("compare: no coverage fractions given");
  for (double c : options.coverages)
    if (!(c > 0.0 && c <= 1.0))
      throw InputError("compare: coverage " + std::to_string(c) + " is not in (0, 1]");

  CompareReport report;
  report.scenario = s.name;
  report.seed_source = options.vision_seed ? "vision" : "config";
  report.runs = options.runs;
  report.seed = s.seed;
  report.rho_true = rho_from_deg(s.truth_rho);

  const IcpBaseline icp(part.outer, options.icp);
  const size_t nc = options.coverages.size(), nm = method_names().size();
  // Per coverage, per method, per run.
  std::vector<std::vector<std::vector<Vec4>>> errors(nc, std::vector<std::vector<Vec4>>(nm));
  std::vector<std::vector<std::vector<double>>> edges(nc, std::vector<std::vector<double>>(nm)),
      times(nc, std::vector<std::vector<double>>(nm));
  std::vector<std::vector<int>> converged(nc, std::vector<int>(nm, 0));
  std::vector<double> counts(nc, 0.0);
  std::vector<std::vector<Vec4>> observability(nc);

  for (int run = 0; run < options.runs; ++run) {
    Scenario sr = s;
    sr.seed = s.seed + static_cast<unsigned>(run);
    SimulationSetup setup = prepare_simulation(sr, part);
    double seed_ms = 0.0;
    if (options.vision_seed) {
      const auto t0 = Clock::now();
      seed_from_vision(setup);
      seed_ms = ms_since(t0);
    }
    RunOptions ro;
    ro.sram = false;  // plain admittance: the same contact data whatever the method
    ro.noise_seed = sr.seed;
    const RunResult lap = run_contouring(setup, ro);
    if (options.show_progress) std::fprintf(stderr, "\rcompare: run %d/%d", run + 1, options.runs);

    // Where the lap starts and how long it lasts on the planned path (overlap excluded).
    size_t first = 0;
    while (first < setup.path.size() && setup.path[first].lead_in) ++first;
    if (first >= setup.path.size()) throw InputError(located(s.path, 0, "the planned path has no lap"));
    const double lap_mm = setup.path.back().s_mm - setup.path[first].s_mm - s.overlap_mm;
    const double lap_s = std::max(lap_mm, 0.0) / s.feed_mm_per_s;

    RegistrationConfig rc = registration_config(sr);
    rc.rho0 = setup.rho_seed;
    rc.P0 = setup.P_seed;
    const double r_nominal = rc.tool.radius_mm;
    const CadModel& truth = *setup.truth;

    for (size_t ic = 0; ic < nc; ++ic) {
      const double t_end = setup.path[first].t_s + options.coverages[ic] * lap_s;
      std::vector<Observation> obs;
      for (size_t i = 0; i < lap.observation_log.size(); ++i)
        if (lap.observation_t_s[i] <= t_end) obs.push_back(lap.observation_log[i]);
      if (obs.size() < 3)
        throw InputError(located(s.path, 0, "coverage " + std::to_string(options.coverages[ic]) +
                                                " of the lap gives fewer than 3 contact observations"));
      counts[ic] += obs.size();

      auto record = [&](size_t m, const Vec4& rho, double ms, bool ok) {
        errors[ic][m].push_back(rho - setup.rho_true);
        edges[ic][m].push_back(edge_error_mm(part.outer, rho, r_nominal, truth, setup.tool_radius_true_mm));
        times[ic][m].push_back(ms);
        converged[ic][m] += ok ? 1 : 0;
      };

      auto t0 = Clock::now();
      Registration reg(setup.nominal, rc);
      for (const Observation& o : obs) reg.add(o);
      const SolveReport sr_report = reg.solve();
      record(0, reg.rho(), ms_since(t0), sr_report.converged);

      const std::vector<Vec2> contacts = nominal_contact_points(obs, rc.tool);
      std::vector<Vec2> normals;
      normals.reserve(obs.size());
      for (const Observation& o : obs) normals.push_back(-o.u_n);  // outward from the part
      t0 = Clock::now();
      const IcpResult p2p = icp.align(contacts, normals, setup.rho_seed, IcpKind::PointToPoint);
      record(1, p2p.rho, ms_since(t0), p2p.converged);
      t0 = Clock::now();
      const IcpResult p2l = icp.align(contacts, normals, setup.rho_seed, IcpKind::PointToPlane);
      record(2, p2l.rho, ms_since(t0), p2l.converged);
      record(3, setup.rho_seed, seed_ms, true);

      // Peers given the radius a tool setter measures: true, and true + 0.02 mm.
      auto with_radius = [&](size_t m, double radius_mm, IcpKind kind) {
        ToolModel tool = rc.tool;
        tool.radius_mm = radius_mm;
        const std::vector<Vec2> pts = nominal_contact_points(obs, tool);
        const auto t1 = Clock::now();
        IcpResult res = icp.align(pts, normals, setup.rho_seed, kind);
        const double ms = ms_since(t1);
        res.rho[kDr] = radius_mm - r_nominal;
        record(m, res.rho, ms, res.converged);
      };
      const double r_true = setup.tool_radius_true_mm;
      with_radius(4, r_true, IcpKind::PointToPoint);
      with_radius(5, r_true, IcpKind::PointToPlane);
      with_radius(6, r_true, IcpKind::Generalized);
      with_radius(7, r_true + 0.02, IcpKind::PointToPoint);
      with_radius(8, r_true + 0.02, IcpKind::Generalized);

      // Observability of SRAM's estimate: the data's information whitened by the prior.
      {
        const Mat2 S_inv = rc.S.inverse();
        const NormalEquations ne = evaluate_cost(obs, reg.correspondences(), reg.rho(), reg.rho(), Mat4::Zero(), S_inv,
                                                 rc.tool, rc.contact_model, false);
        const Mat4 L = Eigen::LLT<Mat4>(rc.P0).matrixL();
        const Mat4 W = L.transpose() * ne.information * L;
        const Vec4 ev = Eigen::SelfAdjointEigenSolver<Mat4>(0.5 * (W + W.transpose())).eigenvalues();
        observability[ic].push_back(ev);
        if (ev.minCoeff() < kObservableRatio && sr_report.converged) converged[ic][0] -= 1;  // never "converged"
      }
    }
  }
  if (options.show_progress) std::fprintf(stderr, "\n");

  for (size_t ic = 0; ic < nc; ++ic) {
    CoverageResult cr;
    cr.coverage = options.coverages[ic];
    cr.observations = counts[ic] / options.runs;
    for (size_t m = 0; m < nm; ++m) {
      MethodStats st;
      st.method = method_names()[m];
      Vec4 sum = Vec4::Zero(), sq = Vec4::Zero();
      double edge_sq = 0.0;
      for (size_t r = 0; r < errors[ic][m].size(); ++r) {
        sum += errors[ic][m][r];
        sq += errors[ic][m][r].cwiseAbs2();
        edge_sq += edges[ic][m][r] * edges[ic][m][r];
      }
      const double n = static_cast<double>(errors[ic][m].size());
      st.error_mean = sum / n;
      st.error_rms = (sq / n).cwiseSqrt();
      st.edge_error_mm = std::sqrt(edge_sq / n);
      st.time_ms = median(times[ic][m]);
      st.converged_runs = converged[ic][m];
      if (m == 0 && !observability[ic].empty()) {
        Vec4 ev = Vec4::Zero();
        double left = 0.0;
        for (const Vec4& e : observability[ic]) {
          ev += e;
          for (int k = 0; k < 4; ++k) left += e[k] < 1.0 ? 1.0 : 0.0;
        }
        st.observability = ev / observability[ic].size();
        st.directions_left_to_prior = left / observability[ic].size();
      }
      cr.methods.push_back(st);
    }
    report.results.push_back(cr);
  }
  return report;
}

nlohmann::json compare_json(const CompareReport& r) {
  using nlohmann::json;
  json j;
  j["scenario"] = r.scenario;
  j["runs"] = r.runs;
  j["seed"] = r.seed;
  j["seed_source"] = r.seed_source;
  j["rho_true"] = rho_json(r.rho_true);
  j["methods"] = method_names();
  json coverages = json::array(), results = json::array(), ratios = json::array();
  for (const CoverageResult& c : r.results) {
    coverages.push_back(c.coverage);
    json methods = json::object();
    for (const MethodStats& m : c.methods) {
      methods[m.method] = {{"error_rho", rho_json(m.error_mean)},
                           {"error_rho_rms", rho_json(m.error_rms)},
                           {"edge_error_mm", number_json(m.edge_error_mm)},
                           {"time_ms", number_json(m.time_ms)},
                           {"converged_runs", m.converged_runs}};
      if (m.method == "sram") {
        methods[m.method]["observability_eigenvalues"] = {number_json(m.observability[0]), number_json(m.observability[1]),
                                                         number_json(m.observability[2]), number_json(m.observability[3])};
        methods[m.method]["directions_left_to_prior"] = m.directions_left_to_prior;
      }
    }
    results.push_back({{"coverage", c.coverage}, {"observations", c.observations}, {"methods", methods}});
    const MethodStats *s = find_method(c, "sram"), *p = find_method(c, "icp_p2p"), *l = find_method(c, "icp_p2l");
    ratios.push_back({{"coverage", c.coverage},
                      {"edge_error_sram_over_icp_p2p", number_json(s->edge_error_mm / p->edge_error_mm)},
                      {"edge_error_sram_over_icp_p2l", number_json(s->edge_error_mm / l->edge_error_mm)},
                      {"time_sram_over_icp_p2p", number_json(s->time_ms / p->time_ms)},
                      {"time_sram_over_icp_p2l", number_json(s->time_ms / l->time_ms)}});
  }
  j["coverages"] = coverages;
  j["results"] = results;
  j["ratios"] = ratios;
  return j;
}

std::string compare_table(const CompareReport& r) {
  std::ostringstream out;
  char line[512];
  std::snprintf(line, sizeof line,
                "Scenario %s, %d run(s), seed %s; error = estimate - truth (mean over runs), edge = RMS path "
                "error the estimate leaves, time = median wall time of one solve.\n\n",
                r.scenario.c_str(), r.runs, r.seed_source == "vision" ? "from the camera (vision)" : "from the config prior");
  out << line;
  out << "| coverage | obs | method | dx mm | dy mm | theta deg | dr mm | edge RMS mm | time ms |\n"
         "|---:|---:|---|---:|---:|---:|---:|---:|---:|\n";
  for (const CoverageResult& c : r.results) {
    for (const MethodStats& m : c.methods) {
      const std::array<double, 4> e = rho_to_deg(m.error_mean);
      std::snprintf(line, sizeof line, "| %.0f%% | %.0f | %s | %+.4f | %+.4f | %+.4f | %+.4f | %.4f | %.3f |\n",
                    100.0 * c.coverage, c.observations, m.method.c_str(), e[0], e[1], e[2], e[3], m.edge_error_mm,
                    m.time_ms);
      out << line;
    }
  }
  out << "\nSRAM observability (eigenvalues of the prior-whitened data information, ascending; < 1: the prior "
         "knows more than the data; converged only if all >= 100):\n\n| coverage | eigenvalues | left to prior | sram converged runs |\n|---:|---|---:|---:|\n";
  for (const CoverageResult& c : r.results) {
    const MethodStats* s = find_method(c, "sram");
    std::snprintf(line, sizeof line, "| %.0f%% | %.3g, %.3g, %.3g, %.3g | %.1f | %d/%d |\n", 100.0 * c.coverage,
                  s->observability[0], s->observability[1], s->observability[2], s->observability[3],
                  s->directions_left_to_prior, s->converged_runs, r.runs);
    out << line;
  }
  out << "\nSRAM / ICP ratios (edge error; time):\n\n| coverage | edge / icp_p2p | edge / icp_p2l | time / icp_p2p | time / icp_p2l |\n"
         "|---:|---:|---:|---:|---:|\n";
  for (const CoverageResult& c : r.results) {
    const MethodStats *s = find_method(c, "sram"), *p = find_method(c, "icp_p2p"), *l = find_method(c, "icp_p2l");
    std::snprintf(line, sizeof line, "| %.0f%% | %.3g | %.3g | %.3g | %.3g |\n", 100.0 * c.coverage,
                  s->edge_error_mm / p->edge_error_mm, s->edge_error_mm / l->edge_error_mm, s->time_ms / p->time_ms,
                  s->time_ms / l->time_ms);
    out << line;
  }
  return out.str();
}

void write_compare_png(const CompareReport& r, const std::string& path) {
  Figure fig;
  fig.width_px = 1600;
  fig.height_px = 700;
  fig.cols = 2;
  fig.title = "SRAM vs PCL ICP vs seed (" + r.scenario + ", " + std::to_string(r.runs) + " runs)";
  Panel edge, time;
  edge.title = "Edge error (RMS path error left)";
  edge.xlabel = "outline covered (%)";
  edge.ylabel = "edge error (mm)";
  edge.log_y = true;
  time.title = "Time per solve (median)";
  time.xlabel = "outline covered (%)";
  time.ylabel = "time (ms)";
  time.log_y = true;
  const std::vector<int> colors{color::blue, color::orange, color::green, color::gray, color::red,
                                color::purple, color::brown, color::pink, color::cyan};
  const std::vector<std::string> labels{"SRAM (batch)", "PCL ICP point-to-point", "PCL ICP point-to-plane",
                                        r.seed_source == "vision" ? "vision seed alone" : "config prior alone",
                                        "ICP p2p, true radius", "ICP p2l, true radius", "PCL GICP, true radius",
                                        "ICP p2p, radius +0.02", "GICP, radius +0.02"};
  for (size_t m = 0; m < method_names().size(); ++m) {
    Series e, t;
    e.label = t.label = labels[m];
    e.color = t.color = colors[m];
    e.width = t.width = 2.0;
    for (const CoverageResult& c : r.results) {
      const MethodStats* st = find_method(c, method_names()[m]);
      e.x.push_back(100.0 * c.coverage);
      e.y.push_back(st->edge_error_mm);
      t.x.push_back(100.0 * c.coverage);
      t.y.push_back(st->time_ms);
    }
    edge.series.push_back(e);
    if (method_names()[m] != "seed") time.series.push_back(t);
  }
  fig.panels = {edge, time};
  write_png(fig, path);
}

}  // namespace sram::app
