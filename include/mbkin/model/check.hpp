#pragma once
/// \file
/// \brief The check of a loaded model (`mbkin check`, the Python module's Model.check): its counts
///        and degrees of freedom, its assembly at t0 from the file's guess, and the equations of
///        \f$\Phi_q\f$ that depend on the others there, as values and as the command's report text.
///        One implementation, so that the command and the module say the same words.
///
/// \code
///   const mbkin::Model model = mbkin::loadModel("fourbar.json", /*requireDetermined=*/false);
///   const mbkin::CheckReport c = mbkin::checkModel(model, "fourbar.json");
///   std::cout << c.text;                                   // what `mbkin check` prints on stdout
///   for (const std::string& p : c.problems) std::cerr << p; // and on stderr, after "mbkin check: "
/// \endcode

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/QR>

#include <mbkin/analysis/redundancy.hpp>
#include <mbkin/core/error.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>
#include <mbkin/system/runtime_system.hpp>

namespace mbkin {

/// \brief Pivots of the QR of \f$\Phi_q^T\f$ below this fraction of the largest count as zero.
///        Newton converges (slowly) even onto a singular pose, where the pivot left is about the
///        square root of the residual, so the threshold sits far above round-off; a sound
///        mechanism's smallest pivot is many orders larger.
inline constexpr double kCheckRankThreshold = 1e-6;

/// \brief The values of input slots a check's solves read (a model whose drivers call back into a
///        program: the Python module's time functions at t0); none by default.
struct CheckInputs {
  const double* values = nullptr;         ///< value of each slot
  const double* rates = nullptr;          ///< first time derivative of each slot
  const double* accelerations = nullptr;  ///< second time derivative of each slot
  int count = 0;                          ///< number of slots; 0: the model's own laws
};

/// \brief What checkModel() found.
struct CheckReport {
  std::string name;  ///< the model's name
  int bodies = 0, coordinates = 0, equations = 0, jointEquations = 0, driverEquations = 0, degreesOfFreedom = 0;
  bool determined = false;  ///< as many equations as coordinates
  bool assembled = false;   ///< the assembly at t0 converged
  int iterations = 0;       ///< of the assembly
  double residual = std::numeric_limits<double>::quiet_NaN();       ///< of the assembly
  int rank = -1;                                                     ///< of \f$\Phi_q\f$ at the pose; -1 when not evaluated
  double smallestPivot = std::numeric_limits<double>::quiet_NaN();  ///< relative to the largest
  std::vector<std::string> dependent;  ///< the equations that depend on the others, in words
  std::vector<std::string> problems;   ///< what `mbkin check` says on stderr, without its "mbkin check: "
  std::vector<std::size_t> problemAt;  ///< per problem: the length of text when it was found (the order of the two streams)
  std::string text;                    ///< what `mbkin check` prints on stdout
  Eigen::VectorXd q;                   ///< the assembled (or last) pose
  bool ok = false;                     ///< determined, assembled, full rank
};

namespace detail {

inline std::string checkNumber(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

}  // namespace detail

/// \brief Checks \p model (loaded from \p path, which the report names) at its t0 from its guess:
///        the counts; for a model that is not kinematically determined, the drivers missing or (too
///        many equations) a least-squares assembly and its repeated equations
///        (mbkin::checkRedundancy); else Newton's assembly with SparseLUPolicy and the rank of
///        \f$\Phi_q\f$ there by a column-pivoting QR of \f$\Phi_q^T\f$ (independent equations first;
///        those after its rank are dependent, named). \p inputs: the input slots' values, if any.
inline CheckReport checkModel(const Model& model, const std::string& path, const CheckInputs& inputs = {}) {
  const RuntimeSystem& sys = model.system;
  const detail::InputFrame frame{inputs.values, inputs.rates, inputs.accelerations, inputs.count};
  CheckReport c;
  std::ostringstream out;
  const auto problem = [&c, &out](std::string p) {
    c.problems.push_back(std::move(p));
    c.problemAt.push_back(out.str().size());
  };
  const auto finish = [&c, &out](const Eigen::VectorXd& q) {
    c.text = out.str();
    c.q = q;
    return c;
  };
  c.name = model.name;
  c.bodies = sys.bodyCount();
  c.coordinates = sys.coordinates();
  c.equations = sys.equations();
  c.driverEquations = sys.driverEquations();
  c.jointEquations = sys.equations() - sys.driverEquations();
  c.degreesOfFreedom = sys.coordinates() - c.jointEquations;
  c.determined = sys.determined();
  out << "model: " << model.name << " (" << path << ")\n"
      << "  " << sys.counts() << ", " << sys.constraintCount() << " joints and drivers\n"
      << "  degrees of freedom: " << c.degreesOfFreedom << " (" << sys.coordinates() << " coordinates - "
      << c.jointEquations << " joint equations), " << sys.driverEquations() << " driven\n"
      << "  kinematically determined: " << (sys.determined() ? "yes" : "no") << '\n';
  Eigen::VectorXd q = model.guess;
  if (!sys.determined()) {
    // with too few equations, the drivers missing are counted; with too many, the set is assembled
    // by least squares from the file's guess and its repeated equations are named, for the
    // designer to remove
    const int missing = sys.coordinates() - sys.equations();
    if (missing > 0 || sys.bodyCount() == 0) {
      problem(path + ": the mechanism is not kinematically determined: " + sys.counts() +
              (sys.bodyCount() == 0 ? std::string("; add bodies")
                                    : "; " + std::to_string(missing) +
                                          " more equation(s) are needed (a driver per degree of freedom)"));
    } else {
      const SolveReport ls = solvePositionLeastSquares(sys, q, model.t0);
      c.residual = ls.residual;
      c.iterations = ls.iterations;
      c.assembled = static_cast<bool>(ls);
      out << "  least-squares assembly at t0 = " << model.t0 << " s: " << (ls ? "converged" : "FAILED")
          << ", residual " << detail::checkNumber(ls.residual) << '\n';
      try {
        const RedundancyReport r = checkRedundancy(sys, q, model.t0);
        out << "  " << r.message << '\n';
        c.rank = r.rank;
        for (const RedundantEquation& e : r.redundant) c.dependent.push_back(sys.describeEquation(e.row));
      } catch (const Error& e) {
        problem(path + ": cannot evaluate the Jacobian: " + e.what());
      }
      problem(path + ": the mechanism is not kinematically determined: " + sys.counts() + "; " +
              std::to_string(-missing) +
              " equation(s) too many: remove the repeated equations named above (a joint that "
              "repeats another's, or one of a weaker kind: a spherical for a revolute)");
    }
    out << "FAILED\n";
    return finish(q);
  }
  bool ok = true;
  try {
    KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(sys);
    if (inputs.count > 0) solver.setInputs(frame.values, frame.count, frame.rates, frame.accelerations);
    const SolveReport r = solver.solvePosition(q, model.t0);
    c.iterations = r.iterations;
    c.residual = r.residual;
    c.assembled = static_cast<bool>(r);
    out << "  assembly at t0 = " << model.t0 << " s: " << (r ? "converged in " : "FAILED after ") << r.iterations
        << " iteration" << (r.iterations == 1 ? "" : "s") << ", residual " << detail::checkNumber(r.residual) << '\n';
    if (!r) {
      std::ostringstream s;
      s << path << ": no assembly at t0 = " << model.t0 << " s: " << r.message;
      problem(s.str());
      ok = false;
    }
  } catch (const Error& e) {
    std::ostringstream s;
    s << path << ": no assembly at t0 = " << model.t0 << " s: " << e.what();
    problem(s.str());
    return finish(q);
  }
  try {
    // the equations of Phi_q that depend on the others: a column-pivoting QR of Phi_q^T puts
    // independent equations first; those after its rank are dependent
    RuntimeSystem::Data d(sys);
    d.inputs = inputs.count > 0 ? &frame : nullptr;
    sys.evaluate(q, model.t0, kEvalPhi | kEvalJacobian, d);
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(d.J.transpose());
    qr.setThreshold(kCheckRankThreshold);
    c.rank = static_cast<int>(qr.rank());
    const Eigen::Index k = std::min(qr.matrixR().rows(), qr.matrixR().cols());
    c.smallestPivot =
        k > 0 ? std::abs(qr.matrixR()(k - 1, k - 1)) / std::max(std::abs(qr.matrixR()(0, 0)), 1e-300) : 0.0;
    std::vector<int> rows;
    for (Eigen::Index j = c.rank; j < d.J.rows(); ++j) rows.push_back(qr.colsPermutation().indices()[j]);
    const char* where = ok ? "assembled pose" : "last pose";
    if (rows.empty()) {
      out << "  Jacobian at the " << where << ": full rank (" << c.rank << "), smallest relative pivot "
          << detail::checkNumber(c.smallestPivot) << '\n';
    } else {
      out << "  Jacobian at the " << where << ": rank " << c.rank << " of " << sys.equations() << " (pivots below "
          << detail::checkNumber(kCheckRankThreshold) << " of the largest count as zero); " << rows.size()
          << " equation" << (rows.size() == 1 ? " depends" : "s depend") << " on the others:\n";
      for (int row : rows) {
        out << "    " << sys.describeEquation(row) << '\n';
        c.dependent.push_back(sys.describeEquation(row));
      }
      problem(path + ": the Jacobian at the " + where + " is singular (rank " + std::to_string(c.rank) + " of " +
              std::to_string(sys.equations()) + ")");
      ok = false;
    }
  } catch (const Error& e) {
    problem(path + ": cannot evaluate the Jacobian: " + e.what());
    ok = false;
  }
  out << (ok ? "ok\n" : "FAILED\n");
  c.ok = ok;
  return finish(q);
}

}  // namespace mbkin
