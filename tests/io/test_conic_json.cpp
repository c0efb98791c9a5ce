// Conic problem files (docs/conic-json.md): exact round trips, and errors that name the
// file, the field with its index, and the value.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "hoclbf/io/conic_json.hpp"

namespace {

namespace fs = std::filesystem;
using hoclbf::conic::Backend;
using hoclbf::conic::Cone;
using hoclbf::conic::ConeType;
using hoclbf::conic::Problem;
using hoclbf::conic::Settings;
using hoclbf::conic::SparseMatrix;
using hoclbf::io::ConicFileError;
using hoclbf::io::ConicProblemFile;
using nlohmann::json;

/// A fresh, empty directory per test, so file-system checks see only that test's files.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("hoclbf_io_" + std::string(info->test_suite_name()) + "_" + info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::size_t count_entries(const fs::path& dir) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), {}));
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A small valid document: n = 3, m = 5 (one equality, two orthant rows, an SOC of 2).
json valid_document() {
  return json::parse(R"({
    "name": "small",
    "n": 3, "m": 5,
    "P": {"rows": [0, 0, 2], "cols": [0, 1, 2], "vals": [2.0, 0.5, 1.0]},
    "q": [1.0, -1.0, 0.5],
    "A": {"rows": [0, 1, 2, 3, 4, 0], "cols": [0, 1, 2, 0, 1, 2], "vals": [1, 1, 1, -1, 2, 3]},
    "b": [1.0, 2.0, 3.0, 4.0, 5.0],
    "cones": [{"type": "zero", "dim": 1}, {"type": "nonnegative", "dim": 2},
              {"type": "soc", "dim": 2}]
  })");
}

/// The message of the ConicFileError that parsing `doc` as "problem.json" throws.
std::string parse_error_of(const json& doc) {
  try {
    hoclbf::io::parse_conic_problem(doc.dump(), "problem.json");
  } catch (const ConicFileError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string parse_error_of_text(const std::string& text) {
  try {
    hoclbf::io::parse_conic_problem(text, "problem.json");
  } catch (const ConicFileError& e) {
    return e.what();
  }
  return "(no error)";
}

using ::testing::HasSubstr;
using ::testing::StartsWith;

// ---- round trips --------------------------------------------------------------------------

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

::testing::AssertionResult same_matrix(const SparseMatrix& a, const SparseMatrix& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols() || a.nonZeros() != b.nonZeros()) {
    return ::testing::AssertionFailure() << "shapes or nonzero counts differ";
  }
  for (int j = 0; j < a.outerSize(); ++j) {
    SparseMatrix::InnerIterator ia(a, j), ib(b, j);
    for (; ia && ib; ++ia, ++ib) {
      if (ia.row() != ib.row() || !same_bits(ia.value(), ib.value())) {
        return ::testing::AssertionFailure()
               << "entry (" << ia.row() << ", " << j << ") differs: " << ia.value() << " vs "
               << ib.value() << " at row " << ib.row();
      }
    }
    if (ia || ib) return ::testing::AssertionFailure() << "column " << j << " lengths differ";
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult same_vector(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << "sizes differ";
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (!same_bits(a[i], b[i])) {
      return ::testing::AssertionFailure() << "entry " << i << ": " << a[i] << " vs " << b[i];
    }
  }
  return ::testing::AssertionSuccess();
}

/// Random data with awkward doubles (denormals, -0, 1/3, huge and tiny magnitudes) and an
/// explicit zero in the pattern.
ConicProblemFile random_file(unsigned seed) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> expo(-300, 300);
  const auto awkward = [&]() {
    switch (gen() % 6) {
      case 0:
        return std::ldexp(u(gen), expo(gen));
      case 1:
        return std::numeric_limits<double>::denorm_min() * static_cast<double>(gen() % 1000 + 1);
      case 2:
        return -0.0;
      case 3:
        return 1.0 / 3.0;
      default:
        return u(gen);
    }
  };
  const int n = 7, m = 9;
  ConicProblemFile f;
  f.name = "random " + std::to_string(seed);
  f.description = "round-trip fixture — with UTF-8 ‖·‖ and \"quotes\"";
  std::vector<Eigen::Triplet<double, int>> tp, ta;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i <= j; ++i) {
      if (gen() % 3 == 0) tp.emplace_back(i, j, awkward());
    }
  }
  tp.emplace_back(0, n - 1, 0.0);  // explicit zero: part of the pattern update_P may fill
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < m; ++i) {
      if (gen() % 2 == 0) ta.emplace_back(i, j, awkward());
    }
  }
  f.problem.P.resize(n, n);
  f.problem.P.setFromTriplets(tp.begin(), tp.end(), [](double, double b) { return b; });
  f.problem.A.resize(m, n);
  f.problem.A.setFromTriplets(ta.begin(), ta.end());
  f.problem.P.makeCompressed();
  f.problem.A.makeCompressed();
  f.problem.q = Eigen::VectorXd::NullaryExpr(n, [&]() { return awkward(); });
  f.problem.b = Eigen::VectorXd::NullaryExpr(m, [&]() { return awkward(); });
  f.problem.cones = {{ConeType::SecondOrder, 3},
                     {ConeType::Zero, 2},
                     {ConeType::Nonnegative, 1},
                     {ConeType::SecondOrder, 1},
                     {ConeType::Nonnegative, 2}};
  f.settings.max_iter = 37;
  f.settings.tol_feas = 0.1 + 0.2;  // not representable exactly in decimal short form
  f.settings.backend = Backend::Sparse;
  f.settings.equilibrate = false;
  f.settings.time_limit_s = 2.5;
  return f;
}

TEST(ConicJsonRoundTrip, WriteThenReadGivesBitIdenticalProblem) {
  TempDir dir;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const ConicProblemFile original = random_file(seed);
    const fs::path path = dir.path() / "p.json";
    hoclbf::io::write_conic_problem(path, original);
    const ConicProblemFile back = hoclbf::io::read_conic_problem(path);
    EXPECT_EQ(back.name, original.name);
    EXPECT_EQ(back.description, original.description);
    EXPECT_TRUE(same_matrix(back.problem.P, original.problem.P));
    EXPECT_TRUE(same_matrix(back.problem.A, original.problem.A));
    EXPECT_TRUE(same_vector(back.problem.q, original.problem.q));
    EXPECT_TRUE(same_vector(back.problem.b, original.problem.b));
    ASSERT_EQ(back.problem.cones.size(), original.problem.cones.size());
    for (std::size_t k = 0; k < back.problem.cones.size(); ++k) {
      EXPECT_EQ(back.problem.cones[k].type, original.problem.cones[k].type);
      EXPECT_EQ(back.problem.cones[k].dim, original.problem.cones[k].dim);
    }
  }
}

TEST(ConicJsonRoundTrip, SettingsOverridesSurviveAndOthersStayDefault) {
  TempDir dir;
  const ConicProblemFile original = random_file(3);
  hoclbf::io::write_conic_problem(dir.path() / "p.json", original);
  const Settings s = hoclbf::io::read_conic_problem(dir.path() / "p.json").settings;
  const Settings defaults;
  EXPECT_EQ(s.max_iter, 37);
  EXPECT_TRUE(same_bits(s.tol_feas, 0.1 + 0.2));
  EXPECT_EQ(s.backend, Backend::Sparse);
  EXPECT_FALSE(s.equilibrate);
  EXPECT_EQ(s.time_limit_s, 2.5);
  EXPECT_EQ(s.tol_gap_abs, defaults.tol_gap_abs);
  EXPECT_EQ(s.dense_max_size, defaults.dense_max_size);
  EXPECT_EQ(s.iterative_refinement, defaults.iterative_refinement);
}

// Every floating-point member of Settings, set away from its default, survives a write and a
// read (min_terminate_step_length was once missing from the file format).
TEST(ConicJsonRoundTrip, EveryNumericSettingSurvives) {
  constexpr double Settings::*kMembers[] = {&Settings::time_limit_s,
                                            &Settings::tol_gap_abs,
                                            &Settings::tol_gap_rel,
                                            &Settings::tol_feas,
                                            &Settings::tol_infeas_abs,
                                            &Settings::tol_infeas_rel,
                                            &Settings::tol_ktratio,
                                            &Settings::reduced_tol_gap_abs,
                                            &Settings::reduced_tol_gap_rel,
                                            &Settings::reduced_tol_feas,
                                            &Settings::reduced_tol_infeas_abs,
                                            &Settings::reduced_tol_infeas_rel,
                                            &Settings::reduced_tol_ktratio,
                                            &Settings::max_step_fraction,
                                            &Settings::min_terminate_step_length,
                                            &Settings::equilibrate_min_scaling,
                                            &Settings::equilibrate_max_scaling,
                                            &Settings::static_regularization_constant,
                                            &Settings::static_regularization_proportional,
                                            &Settings::dynamic_regularization_eps,
                                            &Settings::dynamic_regularization_delta,
                                            &Settings::iterative_refinement_reltol,
                                            &Settings::iterative_refinement_abstol,
                                            &Settings::iterative_refinement_stop_ratio,
                                            &Settings::iterative_refinement_mu_fraction,
                                            &Settings::equilibrate_tolerance};
  TempDir dir;
  ConicProblemFile f = random_file(5);
  double v = 0.125;
  for (double Settings::*member : kMembers) {
    f.settings.*member = v;
    v += 0.0078125;
  }
  hoclbf::io::write_conic_problem(dir.path() / "p.json", f);
  const Settings back = hoclbf::io::read_conic_problem(dir.path() / "p.json").settings;
  for (std::size_t k = 0; k < std::size(kMembers); ++k)
    EXPECT_EQ(back.*kMembers[k], f.settings.*kMembers[k]) << "member " << k;
}

TEST(ConicJsonRoundTrip, DefaultSettingsAreNotWritten) {
  ConicProblemFile f = random_file(4);
  f.settings = Settings{};
  const std::string text = hoclbf::io::format_conic_problem(f, "p.json");
  EXPECT_EQ(text.find("\"settings\""), std::string::npos) << text;
}

TEST(ConicJsonRoundTrip, ReferenceBlockSurvives) {
  TempDir dir;
  ConicProblemFile f = random_file(5);
  hoclbf::io::ConicReference ref;
  ref.solver = "cvxopt test";
  ref.objective = -1.0 / 7.0;
  ref.x = Eigen::VectorXd::LinSpaced(7, -1.0 / 3.0, 2.0 / 3.0);
  ref.z = Eigen::VectorXd::LinSpaced(9, 0.1, 0.9);
  f.reference = ref;
  hoclbf::io::write_conic_problem(dir.path() / "p.json", f);
  const auto back = hoclbf::io::read_conic_problem(dir.path() / "p.json");
  ASSERT_TRUE(back.reference.has_value());
  EXPECT_EQ(back.reference->solver, "cvxopt test");
  EXPECT_TRUE(same_bits(back.reference->objective, -1.0 / 7.0));
  EXPECT_TRUE(same_vector(back.reference->x, ref.x));
  EXPECT_TRUE(same_vector(back.reference->z, ref.z));
  EXPECT_EQ(back.reference->s.size(), 0);
}

TEST(ConicJsonRead, MissingPMeansZeroObjectiveMatrix) {
  json doc = valid_document();
  doc.erase("P");
  const auto f = hoclbf::io::parse_conic_problem(doc.dump(), "problem.json");
  EXPECT_EQ(f.problem.P.rows(), 3);
  EXPECT_EQ(f.problem.P.cols(), 3);
  EXPECT_EQ(f.problem.P.nonZeros(), 0);
}

TEST(ConicJsonRead, TripletsBecomeTheStatedMatrix) {
  const auto f = hoclbf::io::parse_conic_problem(valid_document().dump(), "problem.json");
  Eigen::MatrixXd A_expected(5, 3);
  A_expected << 1, 0, 3, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, 2, 0;
  EXPECT_EQ(Eigen::MatrixXd(f.problem.A), A_expected);
  EXPECT_EQ(f.problem.P.coeff(0, 1), 0.5);
  EXPECT_EQ(f.problem.P.coeff(1, 0), 0.0);  // upper triangle only
  EXPECT_EQ(f.name, "small");
}

// ---- writer errors ------------------------------------------------------------------------

TEST(ConicJsonWrite, NaNIsRefusedAndNothingIsWritten) {
  TempDir dir;
  ConicProblemFile f = random_file(6);
  f.problem.q[2] = std::numeric_limits<double>::quiet_NaN();
  try {
    hoclbf::io::write_conic_problem(dir.path() / "p.json", f);
    FAIL() << "no exception";
  } catch (const ConicFileError& e) {
    EXPECT_THAT(e.what(), HasSubstr("p.json: "));
    EXPECT_THAT(e.what(), HasSubstr("q[2]: it is NaN"));
  }
  EXPECT_EQ(count_entries(dir.path()), 0u);
}

TEST(ConicJsonWrite, FailedWriteLeavesExistingFileUntouched) {
  TempDir dir;
  const fs::path path = dir.path() / "p.json";
  hoclbf::io::write_conic_problem(path, random_file(7));
  const std::string before = slurp(path);
  ConicProblemFile bad = random_file(8);
  bad.problem.b[0] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(hoclbf::io::write_conic_problem(path, bad), ConicFileError);
  EXPECT_EQ(slurp(path), before);
  EXPECT_EQ(count_entries(dir.path()), 1u);  // no temporary file left next to it
}

TEST(ConicJsonWrite, UnwritableDirectoryNamesTheFile) {
  TempDir dir;
  const fs::path path = dir.path() / "no_such_dir" / "p.json";
  try {
    hoclbf::io::write_conic_problem(path, random_file(9));
    FAIL() << "no exception";
  } catch (const ConicFileError& e) {
    EXPECT_THAT(e.what(), StartsWith(path.string() + ": "));
  }
}

TEST(ConicJsonWrite, LowerTriangleEntryOfPIsRefused) {
  ConicProblemFile f = random_file(10);
  f.problem.P.coeffRef(3, 1) = 1.0;
  EXPECT_THROW(hoclbf::io::format_conic_problem(f, "p.json"), ConicFileError);
}

// ---- reader errors: each names the file, the field (and index) and the value ------------

TEST(ConicJsonReadErrors, MissingFileIsNamed) {
  try {
    hoclbf::io::read_conic_problem("/nonexistent/dir/problem.json");
    FAIL() << "no exception";
  } catch (const ConicFileError& e) {
    EXPECT_THAT(e.what(),
                StartsWith("/nonexistent/dir/problem.json: cannot open the problem file"));
  }
}

TEST(ConicJsonReadErrors, MalformedJsonGivesLineAndColumn) {
  const std::string msg = parse_error_of_text("{\"n\": 3,\n \"m\": ,}");
  EXPECT_THAT(msg, StartsWith("problem.json:2:7: JSON syntax error: "));
  EXPECT_THAT(msg, HasSubstr("line 2"));
}

TEST(ConicJsonReadErrors, TopLevelThatIsNotAnObject) {
  EXPECT_THAT(parse_error_of(json::array({1, 2})),
              StartsWith("problem.json:1: (document): must be an object"));
}

TEST(ConicJsonReadErrors, MissingRequiredField) {
  for (const char* key : {"n", "m", "q", "A", "b", "cones"}) {
    json doc = valid_document();
    doc.erase(key);
    EXPECT_EQ(parse_error_of(doc),
              std::string("problem.json:1: ") + key + ": is required (a missing field)");
  }
}

TEST(ConicJsonReadErrors, MissingTripletArray) {
  json doc = valid_document();
  doc["A"].erase("vals");
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: A.vals: is required (a missing field)");
}

TEST(ConicJsonReadErrors, WrongTypeNamesFieldAndValue) {
  json doc = valid_document();
  doc["q"] = "abc";
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: q: must be an array, got string \"abc\"");
}

TEST(ConicJsonReadErrors, NonNumberEntryNamesIndex) {
  json doc = valid_document();
  doc["b"][3] = true;
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: b[3]: must be a number, got true");
}

TEST(ConicJsonReadErrors, NaNStringNamesFieldAndIndex) {
  json doc = valid_document();
  doc["A"]["vals"][4] = "NaN";
  EXPECT_THAT(parse_error_of(doc),
              StartsWith("problem.json:1: A.vals[4]: is NaN (written \"NaN\")"));
}

TEST(ConicJsonReadErrors, InfinityStringNamesFieldAndIndex) {
  json doc = valid_document();
  doc["b"][1] = "-inf";
  EXPECT_THAT(parse_error_of(doc),
              StartsWith("problem.json:1: b[1]: is infinite (written \"-inf\")"));
}

TEST(ConicJsonReadErrors, NullNumberIsReportedAsNonFinite) {
  json doc = valid_document();
  doc["q"][0] = nullptr;
  EXPECT_THAT(parse_error_of(doc), StartsWith("problem.json:1: q[0]: is null"));
}

TEST(ConicJsonReadErrors, OverflowingLiteralIsNamed) {
  std::string text = valid_document().dump();
  text.replace(text.find("-1.0"), 4, "-1e400");
  EXPECT_THAT(parse_error_of_text(text), HasSubstr("1e400"));
  EXPECT_THAT(parse_error_of_text(text), StartsWith("problem.json:1:"));
}

TEST(ConicJsonReadErrors, RowIndexOutOfRange) {
  json doc = valid_document();
  doc["A"]["rows"][1] = 5;
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: A.rows[1]: = 5 is out of range [0, 5) (m = 5)");
}

TEST(ConicJsonReadErrors, NegativeColumnIndex) {
  json doc = valid_document();
  doc["P"]["cols"][2] = -1;
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: P.cols[2]: = -1 is out of range [0, 3) (n = 3)");
}

TEST(ConicJsonReadErrors, FractionalIndex) {
  json doc = valid_document();
  doc["A"]["cols"][0] = 1.5;
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: A.cols[0]: must be an integer, got 1.5");
}

TEST(ConicJsonReadErrors, VectorLengthDisagreesWithN) {
  json doc = valid_document();
  doc["q"].erase(2);
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: q: has 2 entries, expected n = 3");
}

TEST(ConicJsonReadErrors, VectorLengthDisagreesWithM) {
  json doc = valid_document();
  doc["b"].push_back(6.0);
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: b: has 6 entries, expected m = 5");
}

TEST(ConicJsonReadErrors, TripletArraysOfDifferentLengths) {
  json doc = valid_document();
  doc["A"]["vals"].erase(0);
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: A.vals: has 5 entries but A.rows has 6");
}

TEST(ConicJsonReadErrors, DuplicateTripletNamesBothEntries) {
  json doc = valid_document();
  doc["A"]["rows"][5] = 0;
  doc["A"]["cols"][5] = 0;
  EXPECT_EQ(parse_error_of(doc),
            "problem.json:1: A.rows[5]: lists entry (0, 0) twice: A.vals[0] and A.vals[5]");
}

TEST(ConicJsonReadErrors, EntryBelowDiagonalOfP) {
  json doc = valid_document();
  doc["P"]["rows"][1] = 1;
  doc["P"]["cols"][1] = 0;
  EXPECT_THAT(
      parse_error_of(doc),
      StartsWith("problem.json:1: P.rows[1]: entry 1 of P at (1, 0) is below the diagonal"));
}

TEST(ConicJsonReadErrors, ConeDimensionsNotSummingToM) {
  json doc = valid_document();
  doc["cones"][1]["dim"] = 1;
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: cones: dimensions add up to 4, expected m = 5");
}

TEST(ConicJsonReadErrors, ConeOfSizeZero) {
  json doc = valid_document();
  doc["cones"][2]["dim"] = 0;
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: cones[2].dim: must be ≥ 1, got 0");
}

TEST(ConicJsonReadErrors, UnknownConeType) {
  json doc = valid_document();
  doc["cones"][0]["type"] = "psd";
  EXPECT_EQ(parse_error_of(doc),
            "problem.json:1: cones[0].type: must be \"zero\", \"nonnegative\" or \"soc\", got "
            "\"psd\"");
}

TEST(ConicJsonReadErrors, ZeroVariables) {
  json doc = valid_document();
  doc["n"] = 0;
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: n: must be ≥ 1, got 0");
}

TEST(ConicJsonReadErrors, UnknownTopLevelField) {
  json doc = valid_document();
  doc["setings"] = json::object();
  EXPECT_THAT(parse_error_of(doc), StartsWith("problem.json:1: setings: is not a known field"));
}

TEST(ConicJsonReadErrors, DuplicateKey) {
  std::string text = valid_document().dump();
  text.insert(1, "\"q\": [0, 0, 0], ");
  EXPECT_EQ(parse_error_of_text(text), "problem.json:1: q: appears twice in one object");
}

TEST(ConicJsonReadErrors, UnknownSetting) {
  json doc = valid_document();
  doc["settings"] = {{"max_iters", 10}};
  EXPECT_THAT(parse_error_of(doc),
              StartsWith("problem.json:1: settings.max_iters: is not a known field"));
}

TEST(ConicJsonReadErrors, SettingOfWrongType) {
  json doc = valid_document();
  doc["settings"] = {{"max_iter", "many"}};
  EXPECT_EQ(parse_error_of(doc),
            "problem.json:1: settings.max_iter: must be an integer, got string \"many\"");
}

TEST(ConicJsonReadErrors, NegativeIntegerSetting) {
  json doc = valid_document();
  doc["settings"] = {{"max_iter", -3}};
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: settings.max_iter: must be ≥ 0, got -3");
}

TEST(ConicJsonReadErrors, UnknownBackend) {
  json doc = valid_document();
  doc["settings"] = {{"backend", "gpu"}};
  EXPECT_EQ(parse_error_of(doc),
            "problem.json:1: settings.backend: must be \"automatic\", \"dense\" or \"sparse\", got "
            "string \"gpu\"");
}

TEST(ConicJsonReadErrors, ReferenceOfWrongLength) {
  json doc = valid_document();
  doc["reference"] = {{"objective", 1.0}, {"x", {1.0, 2.0}}};
  EXPECT_EQ(parse_error_of(doc), "problem.json:1: reference.x: has 2 entries, expected n = 3");
}

TEST(ConicJsonReadErrors, WrongFormatTag) {
  json doc = valid_document();
  doc["format"] = "hoclbf.conic/9";
  EXPECT_THAT(parse_error_of(doc),
              StartsWith("problem.json:1: format: must be \"hoclbf.conic/1\""));
}

TEST(ConicJsonReadErrors, FileErrorsNameThePathGiven) {
  TempDir dir;
  const fs::path path = dir.path() / "bad.json";
  json doc = valid_document();
  doc["A"]["vals"][2] = "nan";
  std::ofstream(path) << doc.dump();
  try {
    hoclbf::io::read_conic_problem(path);
    FAIL() << "no exception";
  } catch (const ConicFileError& e) {
    EXPECT_THAT(e.what(), StartsWith(path.string() + ":1: A.vals[2]: is NaN"));
  }
}

// ---- results ------------------------------------------------------------------------------

TEST(ConicJsonResult, CarriesStatusVectorsAndNullsForNaN) {
  hoclbf::conic::Result r;
  r.status = hoclbf::conic::Status::PrimalInfeasible;
  r.x = Eigen::Vector2d(1.0 / 3.0, -2.0);
  r.s = Eigen::Vector3d(0.0, 1.0, 2.0);
  r.z = Eigen::Vector3d(-1.0, std::numeric_limits<double>::infinity(), 0.5);
  r.iterations = 12;
  r.objective = std::numeric_limits<double>::quiet_NaN();
  r.primal_residual = 1e-9;
  r.backend_used = Backend::Dense;
  const hoclbf::io::Json j = hoclbf::io::result_to_json(r);
  EXPECT_EQ(j.at("status"), "primal_infeasible");  // the spelling solver.hpp documents
  EXPECT_TRUE(j.at("objective").is_null());
  EXPECT_EQ(j.at("iterations"), 12);
  EXPECT_EQ(j.at("primal_residual").get<double>(), 1e-9);
  EXPECT_EQ(j.at("backend"), "dense");
  EXPECT_EQ(j.at("x").at(0).get<double>(), 1.0 / 3.0);
  EXPECT_EQ(j.at("s").size(), 3u);
  EXPECT_TRUE(j.at("z").at(1).is_null());
  // The text form must be valid JSON that reads back to the same value.
  EXPECT_EQ(hoclbf::io::Json::parse(hoclbf::io::format_json(j)), j);
}

}  // namespace
