// Program / workspace split, per-step reference sources, switchable CBF rows and the atom
// table (docs/control.md §Program and workspace, §Per-step references).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "hoclbf/control/controller.hpp"
#include "hoclbf/control/program.hpp"

namespace {

using namespace hoclbf::control;
using Eigen::VectorXd;

// ṗ = v, v̇ = u with a position HOCLF toward p = 2 and a wall HOCBF p ≤ 1 (HOCLBF mode).
System double_integrator() {
  return System(
      2, 1, {}, [](const auto& x, auto& f) { f << x(1), 0.0 * x(1); },
      [](const auto&, auto& B) { B << 0.0, 1.0; });
}

std::shared_ptr<const Program> wall_program() {
  ClfSpec clf;
  clf.name = "position";
  clf.relative_degree = 2;
  clf.group_dim = 1;
  clf.group = VectorField([](const auto& x, auto& s) { s(0) = x(0); });
  clf.target = VectorXd::Constant(1, 2.0);
  CbfSpec wall;
  wall.name = "wall";
  wall.relative_degree = 2;
  wall.h = ScalarField([](const auto& x) { return 1.0 - x(0); });
  return Program::build(double_integrator(), {clf}, {wall}, InputLimits{}.box(0, -1.0, 1.0), {},
                        VectorXd::Zero(2));
}

// A state sequence along a closed loop of `c` (explicit Euler, dt = 0.05) from x0.
std::vector<VectorXd> trajectory(Controller& c, VectorXd x, int steps) {
  std::vector<VectorXd> xs;
  for (int k = 0; k < steps; ++k) {
    xs.push_back(x);
    const StepResult& r = c.step(0.05 * k, x);
    x += 0.05 * VectorXd((VectorXd(2) << x(1), r.u(0)).finished());
  }
  return xs;
}

// Every number a step writes, bit for bit.
std::vector<double> record(Controller& c, const std::vector<VectorXd>& xs) {
  std::vector<double> out;
  for (std::size_t k = 0; k < xs.size(); ++k) {
    const StepResult& r = c.step(0.05 * static_cast<double>(k), xs[k]);
    for (const VectorXd* v : {&r.u, &r.delta, &r.c, &r.p, &r.clf_margin, &r.cbf_margin})
      out.insert(out.end(), v->data(), v->data() + v->size());
    out.push_back(r.objective);
  }
  return out;
}

bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(Program, TwoWorkspacesOnTwoThreadsGiveTheSequentialAnswersBitwise) {
  const auto program = wall_program();
  Controller probe(program);
  VectorXd x1(2), x2(2);
  x1 << -1.0, 0.0;
  x2 << 0.5, 0.8;
  const auto xs1 = trajectory(probe, x1, 120);
  const auto xs2 = trajectory(probe, x2, 120);
  Controller seq(program);
  const std::vector<double> want1 = record(seq, xs1);
  const std::vector<double> want2 = record(seq, xs2);

  Controller a(program), b(program);
  std::vector<double> got1, got2;
  std::thread t1([&] { got1 = record(a, xs1); });
  std::thread t2([&] { got2 = record(b, xs2); });
  t1.join();
  t2.join();
  EXPECT_TRUE(bitwise_equal(got1, want1));
  EXPECT_TRUE(bitwise_equal(got2, want2));
  EXPECT_EQ(a.program().get(), b.program().get());
}

TEST(Program, WorkspacesDoNotShareTargets) {
  const auto program = wall_program();
  Controller a(program), b(program);
  ASSERT_TRUE(a.set_target(0, VectorXd::Constant(1, -3.0)));
  VectorXd x(2);
  x << 0.0, 0.0;
  EXPECT_LT(a.step(0.0, x).u(0), 0.0);  // pulled toward −3
  EXPECT_GT(b.step(0.0, x).u(0), 0.0);  // still toward +2
}

TEST(Controller, SwitchedOffCbfRowIsNotEnforcedAndKeepsThePattern) {
  const auto program = wall_program();
  Controller c(program);
  // At p = 0.99 moving toward the wall at v = 1, the wall HOCBF needs u ≤ −(p̃₁ḣ + p̃₂h)
  // … it brakes hard; without it the CLF pushes on toward p = 2.
  VectorXd x(2);
  x << 0.99, 1.0;
  const double braking = c.step(0.0, x).u(0);
  const Eigen::SparseMatrix<double> A_on = c.problem().A;
  ASSERT_TRUE(c.set_cbf_active(0, false));
  EXPECT_FALSE(c.cbf_active(0));
  const StepResult& r = c.step(0.0, x);
  EXPECT_TRUE(is_solved(r.status));
  EXPECT_GT(r.u(0), braking + 0.1);
  EXPECT_TRUE(std::isnan(r.p(0)) && std::isnan(r.p(1)));
  EXPECT_TRUE(std::isnan(r.cbf_margin(0)));
  // Same sparsity pattern (the row's entries are explicit zeros, not removed).
  const Eigen::SparseMatrix<double>& A_off = c.problem().A;
  ASSERT_EQ(A_off.nonZeros(), A_on.nonZeros());
  for (int j = 0; j <= A_on.cols(); ++j)
    EXPECT_EQ(A_off.outerIndexPtr()[j], A_on.outerIndexPtr()[j]);
  for (Eigen::Index k = 0; k < A_on.nonZeros(); ++k)
    EXPECT_EQ(A_off.innerIndexPtr()[k], A_on.innerIndexPtr()[k]);
  // Back on: the same answer as before.
  c.set_cbf_active(0, true);
  EXPECT_NEAR(c.step(0.0, x).u(0), braking, 1e-9);
}

TEST(Controller, SetCbfActiveRejectsAnIndexOutOfRange) {
  Controller c(wall_program());
  EXPECT_FALSE(c.set_cbf_active(1, false));
  EXPECT_FALSE(c.set_cbf_active(-1, false));
  EXPECT_TRUE(c.cbf_active(0));
}

// A reference source that moves the position target with time: s_f = t.
class RampTarget final : public ReferenceSource {
 public:
  void update(double t, const VectorXd&, Controller& c) noexcept override {
    target_(0) = t;
    c.set_target(0, target_);
    ++calls;
  }
  void reset(const VectorXd& x0, Controller&) noexcept override { reset_x0 = x0(0); }
  int calls = 0;
  double reset_x0 = 0.0;

 private:
  VectorXd target_ = VectorXd::Zero(1);
};

TEST(Controller, ReferenceSourceSetsTheTargetBeforeEveryStep) {
  Controller c(wall_program());
  auto source = std::make_unique<RampTarget>();
  RampTarget* ramp = source.get();
  c.set_reference_source(std::move(source));
  VectorXd x(2);
  x << 0.0, 0.0;
  c.reset(VectorXd::Constant(2, 0.25));
  EXPECT_EQ(ramp->reset_x0, 0.25);
  for (double t : {0.3, -0.4, 0.7}) {
    const StepResult& r = c.step(t, x);
    EXPECT_EQ(r.desired(0), t);  // the planner's s_d = s_f (default gains)
    EXPECT_EQ(r.u(0) > 0.0, t > 0.0);
  }
  EXPECT_EQ(ramp->calls, 3);
  // An invalid state is rejected before the source is consulted.
  c.step(0.0, VectorXd::Constant(2, std::nan("")));
  EXPECT_EQ(ramp->calls, 3);
}

TEST(AtomTable, AKindWithoutAnEntryIsASetupErrorNotAnotherAtomsCone) {
  Atom bogus{"bogus", static_cast<AtomKind>(7), {0}};
  try {
    System sys(
        1, 1, {bogus}, [](const auto& x, auto& f) { f(0) = 0.0 * x(0); },
        [](const auto&, auto& B) { B.setZero(); });
    FAIL() << "a kind without an entry was accepted";
  } catch (const SetupError& e) {
    EXPECT_NE(std::string(e.what()).find("atom table"), std::string::npos) << e.what();
  }
}

TEST(AtomTable, EveryKindHasItsNameAndConvexity) {
  EXPECT_EQ(to_string(AtomKind::Norm), "norm");
  EXPECT_EQ(to_string(AtomKind::Sqrt), "sqrt");
  EXPECT_EQ(to_string(AtomKind::Square), "square");
  EXPECT_TRUE(is_convex(AtomKind::Norm));
  EXPECT_FALSE(is_convex(AtomKind::Sqrt));
  EXPECT_TRUE(is_convex(AtomKind::Square));
}

}  // namespace
