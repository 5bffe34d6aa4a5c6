// Per-call time of Pinocchio's main algorithms on the benchmark states (bench/states, written by
// benches/states.py), printed as JSON on stdout. The same states and the same timing scheme as
// treedyn's fast mode (benches/src/bin/algorithms.rs): each repeat cycles through all the states
// (as Pinocchio's benchmark/timings.cpp cycles through its random configurations) enough times to
// last about --min-ms milliseconds; the result is the median over --repeats repeats.
//
// Usage: timings [--states DIR] [--variant NAME] [--repeats R] [--min-ms MS] [--only MODEL,...]
//
// Built twice by build.sh: "as shipped" (-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, no -march: the
// calls resolve to the precompiled code of libpinocchio_default.so that the Python bindings run)
// and "native" (-O3 -march=native: the algorithms compiled from the headers).
//
// A model whose header says "mimic": true is built with its mimic joints coupled
// (urdf::buildModel(path, model, verbose = false, mimic = true)). Pinocchio's aba, computeMinverse
// and derivatives refuse mimic joints: "aba" is then timed as crba + nonLinearEffects + a Cholesky
// solve of M (Eigen's LLT on the symmetrised M) and "minv" as crba + the Cholesky inverse; the
// derivatives are reported as null.

#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/constrained-dynamics-derivatives.hpp>
#include <pinocchio/algorithm/constrained-dynamics.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal-derivatives.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/impulse-dynamics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/parsers/mjcf.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using Eigen::VectorXd;
// The precompiled instantiations of libpinocchio_default.so take Eigen::Ref<const VectorXs>
// arguments (computeFrameJacobian: VectorXs): pass exactly those types so that the "as shipped"
// build links to them instead of instantiating the templates itself.
typedef Eigen::Ref<const VectorXd> CRef;

// The constraint sets of the constrained-dynamics rows (as CONSTRAINT_SETS of benches/models.py
// and benches/src/lib.rs): point contacts (CONTACT_3D) or welds (CONTACT_6D) on these frames, to
// the universe, in LOCAL_WORLD_ALIGNED; ProximalSettings with mu = 0 and one iteration.
struct ConstraintSet
{
  const char * model;
  bool weld;
  std::vector<std::string> frames;
};
static const std::vector<ConstraintSet> CONSTRAINT_SETS = {
  {"solo12", false, {"FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"}},
  {"anymal", false, {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}},
  {"talos_full", true, {"left_sole_link", "right_sole_link"}},
};

// ---------------------------------------------------------------- the states files

// Value of "key" in the flat JSON header written by states.py (strings unquoted, no escapes
// beyond what file paths need).
static std::string json_value(const std::string & text, const std::string & key)
{
  const std::string pat = "\"" + key + "\":";
  size_t p = text.find(pat);
  if (p == std::string::npos)
    throw std::runtime_error("key '" + key + "' missing in states header");
  p += pat.size();
  while (p < text.size() && isspace((unsigned char)text[p]))
    ++p;
  if (p < text.size() && text[p] == '"')
  {
    std::string out;
    for (++p; p < text.size() && text[p] != '"'; ++p)
    {
      if (text[p] == '\\' && p + 1 < text.size())
        ++p;
      out += text[p];
    }
    return out;
  }
  size_t e = text.find_first_of(",\n}", p);
  return text.substr(p, e - p);
}

struct States
{
  std::string name, path, format, frame;
  bool floating = false, mimic = false;
  int order = 0, nq = 0, nv = 0, count = 0;
  std::vector<VectorXd> q, v, a, tau;
};

static States read_states(const fs::path & header_path)
{
  std::ifstream hf(header_path);
  std::stringstream ss;
  ss << hf.rdbuf();
  const std::string h = ss.str();
  States s;
  s.name = json_value(h, "name");
  s.path = json_value(h, "path");
  s.format = json_value(h, "format");
  s.frame = json_value(h, "frame");
  s.floating = json_value(h, "floating") == "true";
  s.mimic = h.find("\"mimic\":") != std::string::npos && json_value(h, "mimic") == "true";
  s.order = std::stoi(json_value(h, "order"));
  s.nq = std::stoi(json_value(h, "pin_nq"));
  s.nv = std::stoi(json_value(h, "nv"));
  s.count = std::stoi(json_value(h, "count"));
  const fs::path bin = header_path.parent_path() / json_value(h, "pinocchio_file");
  std::ifstream bf(bin, std::ios::binary);
  if (!bf)
    throw std::runtime_error("cannot open " + bin.string());
  // little-endian float64 (x86-64 and aarch64 alike)
  auto read_block = [&](std::vector<VectorXd> & out, int n) {
    out.assign(s.count, VectorXd(n));
    for (auto & x : out)
      if (!bf.read(reinterpret_cast<char *>(x.data()), sizeof(double) * n))
        throw std::runtime_error(bin.string() + " is too short");
  };
  read_block(s.q, s.nq);
  read_block(s.v, s.nv);
  read_block(s.a, s.nv);
  read_block(s.tau, s.nv);
  return s;
}

// ---------------------------------------------------------------- timing

static double now_ns()
{
  return (double)std::chrono::duration_cast<std::chrono::nanoseconds>(
           std::chrono::steady_clock::now().time_since_epoch())
    .count();
}

// ns per call of f(k), k cycling over the count states: median over `repeats` repeats, each of
// `passes` passes over all states, `passes` chosen after a warm-up so that a repeat lasts min_ms.
template<typename F>
static double time_calls(F && f, int count, int repeats, double min_ms)
{
  double t0 = now_ns();
  for (int k = 0; k < count; ++k)
    f(k); // warm-up pass
  double pass_ns = std::max(now_ns() - t0, 1.0);
  long passes = std::max(1L, (long)(min_ms * 1e6 / pass_ns));
  std::vector<double> per_call;
  for (int r = 0; r < repeats; ++r)
  {
    double t = now_ns();
    for (long p = 0; p < passes; ++p)
      for (int k = 0; k < count; ++k)
        f(k);
    per_call.push_back((now_ns() - t) / (double)(passes * count));
  }
  std::sort(per_call.begin(), per_call.end());
  return per_call[per_call.size() / 2];
}

static volatile double g_sink; // keeps results observable

int main(int argc, char ** argv)
{
  std::string states_dir, variant = "pinocchio", only;
  int repeats = 7;
  double min_ms = 20.0;
  if (const char * e = std::getenv("TREEDYN_BENCH_STATES"))
    states_dir = e;
  for (int i = 1; i < argc; ++i)
  {
    std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc)
        throw std::runtime_error("missing value after " + a);
      return argv[++i];
    };
    if (a == "--states")
      states_dir = next();
    else if (a == "--variant")
      variant = next();
    else if (a == "--repeats")
      repeats = std::stoi(next());
    else if (a == "--min-ms")
      min_ms = std::stod(next());
    else if (a == "--only")
      only = "," + next() + ",";
    else
    {
      std::cerr << "usage: timings [--states DIR] [--variant NAME] [--repeats R] [--min-ms MS] "
                   "[--only MODEL,...]\n";
      return 2;
    }
  }
  if (states_dir.empty())
    states_dir = "bench/states";

  std::vector<fs::path> headers;
  for (const auto & entry : fs::directory_iterator(states_dir))
    if (entry.path().extension() == ".json")
      headers.push_back(entry.path());
  if (headers.empty())
  {
    std::cerr << "no states in " << states_dir << " (run benches/states.py first)\n";
    return 1;
  }
  std::vector<States> all;
  for (const auto & h : headers)
    all.push_back(read_states(h));
  std::sort(all.begin(), all.end(), [](const States & x, const States & y) {
    return x.order < y.order;
  });

  std::printf("{\n  \"library\": \"pinocchio\",\n  \"variant\": \"%s\",\n", variant.c_str());
  std::printf("  \"pinocchio_version\": \"%s\",\n", PINOCCHIO_VERSION);
  std::printf(
    "  \"eigen_version\": \"%d.%d.%d\",\n", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION,
    EIGEN_MINOR_VERSION);
#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  std::printf("  \"template_instantiation\": true,\n");
#else
  std::printf("  \"template_instantiation\": false,\n");
#endif
  std::printf("  \"simd\": \"%s\",\n", Eigen::SimdInstructionSetsInUse());
  std::printf("  \"repeats\": %d,\n  \"min_ms\": %g,\n  \"models\": {", repeats, min_ms);

  bool first_model = true;
  for (const States & s : all)
  {
    if (!only.empty() && only.find("," + s.name + ",") == std::string::npos)
      continue;
    pinocchio::Model model;
    if (s.format == "mjcf")
      pinocchio::mjcf::buildModel(s.path, model);
    else if (s.floating)
      pinocchio::urdf::buildModel(s.path, pinocchio::JointModelFreeFlyer(), model, false, s.mimic);
    else
      pinocchio::urdf::buildModel(s.path, model, false, s.mimic);
    if (model.nq != s.nq || model.nv != s.nv)
    {
      std::cerr << s.name << ": the states have (nq, nv) = (" << s.nq << ", " << s.nv
                << ") but the model (" << model.nq << ", " << model.nv << ")\n";
      return 1;
    }
    if (!model.existFrame(s.frame, pinocchio::BODY))
    {
      std::cerr << s.name << ": no BODY frame " << s.frame << "\n";
      return 1;
    }
    const pinocchio::FrameIndex frame = model.getFrameId(s.frame, pinocchio::BODY);
    pinocchio::Data data(model);
    pinocchio::Data::Matrix6x J = pinocchio::Data::Matrix6x::Zero(6, model.nv);
    const int n = s.count;
    const auto & Q = s.q;
    const auto & V = s.v;
    const auto & A = s.a;
    const auto & T = s.tau;

    // forward dynamics and M^-1 of a model with mimic joints: M = crba (upper triangle,
    // symmetrised), its Cholesky factorisation, and a solve of M qdd = tau - nle / the inverse
    Eigen::MatrixXd M_full(model.nv, model.nv);
    Eigen::LLT<Eigen::MatrixXd> llt(model.nv);
    VectorXd qdd(model.nv);
    auto mimic_fd = [&](int k) -> const VectorXd & {
      pinocchio::crba(model, data, CRef(Q[k]));
      const VectorXd & b = pinocchio::nonLinearEffects(model, data, CRef(Q[k]), CRef(V[k]));
      M_full = data.M.selfadjointView<Eigen::Upper>();
      llt.compute(M_full);
      qdd = T[k] - b;
      llt.solveInPlace(qdd);
      return qdd;
    };
    auto mimic_minv = [&](int k) -> const Eigen::MatrixXd & {
      pinocchio::crba(model, data, CRef(Q[k]));
      M_full = data.M.selfadjointView<Eigen::Upper>();
      llt.compute(M_full);
      M_full.setIdentity();
      llt.solveInPlace(M_full);
      return M_full;
    };

    // convention-independent checksums: compared with treedyn's by report.py
    double rnea_sum = 0, aba_sum = 0;
    for (int k = 0; k < n; ++k)
    {
      rnea_sum += pinocchio::rnea(model, data, CRef(Q[k]), CRef(V[k]), CRef(A[k])).sum();
      aba_sum += s.mimic ? mimic_fd(k).sum() : pinocchio::aba(model, data, CRef(Q[k]), CRef(V[k]), CRef(T[k])).sum();
    }

    std::printf(
      "%s\n    \"%s\": {\n      \"nq\": %d, \"nv\": %d, \"count\": %d, \"frame\": \"%s\",\n",
      first_model ? "" : ",", s.name.c_str(), s.nq, s.nv, n, s.frame.c_str());
    std::printf("      \"check\": {\"rnea_sum\": %.12e, \"aba_sum\": %.12e},\n", rnea_sum, aba_sum);
    first_model = false;
    std::printf("      \"ns\": {");
    std::fflush(stdout);

    double ns[10];
    ns[0] = time_calls(
      [&](int k) {
        pinocchio::forwardKinematics(model, data, CRef(Q[k]));
        g_sink = data.oMi.back().translation()[0];
      },
      n, repeats, min_ms);
    ns[1] = time_calls(
      [&](int k) {
        // J is zeroed once: the columns of joints that do not support the frame stay zero
        pinocchio::computeFrameJacobian(model, data, Q[k], frame, pinocchio::LOCAL, J);
        g_sink = J(0, model.nv - 1);
      },
      n, repeats, min_ms);
    ns[2] = time_calls(
      [&](int k) { g_sink = pinocchio::rnea(model, data, CRef(Q[k]), CRef(V[k]), CRef(A[k]))[0]; },
      n, repeats, min_ms);
    ns[3] = time_calls(
      [&](int k) { g_sink = pinocchio::crba(model, data, CRef(Q[k]))(0, 0); }, n, repeats, min_ms);
    ns[4] = s.mimic
              ? time_calls([&](int k) { g_sink = mimic_fd(k)[0]; }, n, repeats, min_ms)
              : time_calls(
                  [&](int k) {
                    g_sink = pinocchio::aba(model, data, CRef(Q[k]), CRef(V[k]), CRef(T[k]))[0];
                  },
                  n, repeats, min_ms);
    ns[5] = time_calls(
      [&](int k) { g_sink = pinocchio::nonLinearEffects(model, data, CRef(Q[k]), CRef(V[k]))[0]; },
      n, repeats, min_ms);
    ns[6] = time_calls(
      [&](int k) {
        g_sink = pinocchio::computeCoriolisMatrix(model, data, CRef(Q[k]), CRef(V[k]))(0, 0);
      },
      n, repeats, min_ms);
    ns[7] = s.mimic
              ? time_calls([&](int k) { g_sink = mimic_minv(k)(0, 0); }, n, repeats, min_ms)
              : time_calls(
                  [&](int k) { g_sink = pinocchio::computeMinverse(model, data, CRef(Q[k]))(0, 0); },
                  n, repeats, min_ms);

    // the derivatives: dtau/dq, dtau/dv and M (upper triangle); dddq/dq, dddq/dv and M^-1
    // (refused for mimic joints: reported as null)
    ns[8] = ns[9] = -1.0;
    if (!s.mimic)
    {
      ns[8] = time_calls(
        [&](int k) {
          pinocchio::computeRNEADerivatives(model, data, CRef(Q[k]), CRef(V[k]), CRef(A[k]));
          g_sink = data.dtau_dq(0, 0);
        },
        n, repeats, min_ms);
      ns[9] = time_calls(
        [&](int k) {
          pinocchio::computeABADerivatives(model, data, CRef(Q[k]), CRef(V[k]), CRef(T[k]));
          g_sink = data.ddq_dq(0, 0);
        },
        n, repeats, min_ms);
    }

    const char * keys[10] = {"fk",       "jacobian", "rnea",     "crba",             "aba",
                             "bias",     "coriolis", "minv",     "rnea_derivatives", "aba_derivatives"};
    for (int i = 0; i < 10; ++i)
      if (ns[i] < 0)
        std::printf("%s\"%s\": null", i ? ", " : "", keys[i]);
      else
        std::printf("%s\"%s\": %.2f", i ? ", " : "", keys[i], ns[i]);

    // constrained dynamics, impulses and their derivatives (after constraintDynamics at the
    // same state, which they read), on the models with a constraint set
    for (const ConstraintSet & cs : CONSTRAINT_SETS)
    {
      if (s.name != cs.model)
        continue;
      std::vector<pinocchio::RigidConstraintModel> cmodels;
      for (const std::string & name : cs.frames)
      {
        if (!model.existFrame(name))
        {
          std::cerr << s.name << ": no frame " << name << "\n";
          return 1;
        }
        const pinocchio::Frame & f = model.frames[model.getFrameId(name)];
        cmodels.emplace_back(
          cs.weld ? pinocchio::CONTACT_6D : pinocchio::CONTACT_3D, model, f.parentJoint, f.placement, 0,
          pinocchio::SE3::Identity(), pinocchio::LOCAL_WORLD_ALIGNED);
      }
      std::vector<pinocchio::RigidConstraintData> cdatas;
      for (const auto & cm : cmodels)
        cdatas.emplace_back(cm);
      pinocchio::initConstraintDynamics(model, data, cmodels, cdatas);
      pinocchio::ProximalSettings prox(1e-12, 0.0, 1);
      const double cd = time_calls(
        [&](int k) {
          g_sink = pinocchio::constraintDynamics(model, data, Q[k], V[k], T[k], cmodels, cdatas, prox)[0];
        },
        n, repeats, min_ms);
      const double imp = time_calls(
        [&](int k) {
          g_sink = pinocchio::impulseDynamics(model, data, Q[k], V[k], cmodels, cdatas, 0.0, prox)[0];
        },
        n, repeats, min_ms);
      const double der = time_calls(
        [&](int k) {
          pinocchio::constraintDynamics(model, data, Q[k], V[k], T[k], cmodels, cdatas, prox);
          pinocchio::computeConstraintDynamicsDerivatives(model, data, cmodels, cdatas, prox);
          g_sink = data.ddq_dq(0, 0);
        },
        n, repeats, min_ms);
      std::printf(
        ", \"constrained_dynamics\": %.2f, \"impulse_dynamics\": %.2f, "
        "\"constrained_dynamics_derivatives\": %.2f",
        cd, imp, der);
    }
    // the regressors in the inertial parameters (treedyn's torque_regressor and energy regressors;
    // Pinocchio's refuse mimic joints: reported as null)
    if (s.mimic)
      std::printf(", \"torque_regressor\": null, \"kinetic_energy_regressor\": null, \"potential_energy_regressor\": null");
    else
    {
      const double ytau = time_calls(
        [&](int k) {
          g_sink = pinocchio::computeJointTorqueRegressor(model, data, Q[k], V[k], A[k])(0, 0);
        },
        n, repeats, min_ms);
      const double ykin = time_calls(
        [&](int k) { g_sink = pinocchio::computeKineticEnergyRegressor(model, data, Q[k], V[k])(0, 0); }, n,
        repeats, min_ms);
      const double ypot = time_calls(
        [&](int k) { g_sink = pinocchio::computePotentialEnergyRegressor(model, data, Q[k])(0, 0); }, n, repeats,
        min_ms);
      std::printf(
        ", \"torque_regressor\": %.2f, \"kinetic_energy_regressor\": %.2f, \"potential_energy_regressor\": %.2f", ytau,
        ykin, ypot);
    }
    // centroidal dynamics: the CoM Jacobian (of the moving bodies), A_G, h_G, dA_G/dt and the
    // derivatives of the centroidal dynamics (computeCentroidalDynamicsDerivatives also gives
    // those of dh_G/dt, which treedyn's centroidal_momentum_derivatives does not compute); the
    // last two refuse mimic joints: null
    {
      const double jc = time_calls(
        [&](int k) { g_sink = pinocchio::jacobianCenterOfMass(model, data, Q[k], false)(0, 0); }, n,
        repeats, min_ms);
      const double ag = time_calls(
        [&](int k) { g_sink = pinocchio::computeCentroidalMap(model, data, Q[k])(0, 0); }, n, repeats,
        min_ms);
      const double hg = time_calls(
        [&](int k) { g_sink = pinocchio::computeCentroidalMomentum(model, data, Q[k], V[k]).linear()[0]; },
        n, repeats, min_ms);
      double dag = -1.0, der = -1.0;
      Eigen::MatrixXd dh_dq(6, model.nv), dhd_dq(6, model.nv), dhd_dv(6, model.nv), dhd_da(6, model.nv);
      if (!s.mimic)
      {
        dag = time_calls(
          [&](int k) {
            g_sink = pinocchio::computeCentroidalMapTimeVariation(model, data, Q[k], V[k])(0, 0);
          },
          n, repeats, min_ms);
        der = time_calls(
          [&](int k) {
            pinocchio::computeCentroidalDynamicsDerivatives(model, data, Q[k], V[k], A[k], dh_dq, dhd_dq, dhd_dv, dhd_da);
            g_sink = dh_dq(0, 0);
          },
          n, repeats, min_ms);
      }
      std::printf(
        ", \"com_jacobian\": %.2f, \"centroidal_map\": %.2f, \"centroidal_momentum\": %.2f", jc, ag, hg);
      const char * dkeys[2] = {"centroidal_map_derivative", "centroidal_derivatives"};
      const double dns[2] = {dag, der};
      for (int i = 0; i < 2; ++i)
        if (dns[i] < 0)
          std::printf(", \"%s\": null", dkeys[i]);
        else
          std::printf(", \"%s\": %.2f", dkeys[i], dns[i]);
    }
    std::printf("}\n    }");
    std::fflush(stdout);
    std::cerr << variant << ": " << s.name << " done\n";
  }
  std::printf("\n  }\n}\n");
  return 0;
}
