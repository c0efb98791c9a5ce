// Campaign files (docs/campaigns.md): grammar errors, the samplers, determinism, statistics.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <numbers>
#include <string>

#include "hoclbf/io/campaign.hpp"
#include "hoclbf/math/quaternion.hpp"

namespace {

using hoclbf::io::Campaign;
using hoclbf::io::CampaignError;
using hoclbf::io::parse_campaign;

// A campaign "file" in the test data folder, so "../../../scenarios/…" resolves.
const std::string kFile = std::string(HOCLBF_SOURCE_DIR) + "/tests/campaign/data/inline.toml";

std::string header(const std::string& scenario = "example1.toml", long runs = 4) {
  return "[campaign]\nscenario = \"../../../scenarios/" + scenario +
         "\"\nruns = " + std::to_string(runs) + "\nseed = 3\n[dispersions]\n";
}

// The message of the CampaignError that parse + precheck of `text` throws ("" if none).
std::string error_of(const std::string& text) {
  try {
    const Campaign c = parse_campaign(text, kFile);
    hoclbf::io::precheck_campaign(c);
  } catch (const CampaignError& e) {
    return e.what();
  }
  return "";
}

double number(const hoclbf::io::Sample& s, const Campaign& c, const std::string& column) {
  for (std::size_t i = 0; i < c.columns.size(); ++i)
    if (c.columns[i] == column) return std::stod(s.values[i]);
  ADD_FAILURE() << "no column " << column;
  return NAN;
}

TEST(CampaignGrammar, UnknownDistributionNamesFileLineAndKey) {
  const std::string e = error_of(header() + "\"model.gain\" = { dist = \"gauss\", mean = 1 }\n");
  EXPECT_NE(e.find("inline.toml:6: model.gain.dist: is not a known distribution: \"gauss\""),
            std::string::npos)
      << e;
}

TEST(CampaignGrammar, NonPositiveStdIsAnError) {
  for (const char* std_text : {"-0.5", "0.0"}) {
    const std::string e = error_of(
        header() + "\"model.gain\" = { dist = \"normal\", mean = 5, std = " + std_text + " }\n");
    EXPECT_NE(e.find("inline.toml:6: model.gain.std: must be > 0, got"), std::string::npos) << e;
  }
}

TEST(CampaignGrammar, BoundsInTheWrongOrderAreAnError) {
  const std::string e =
      error_of(header() + "\"model.gain\" = { dist = \"uniform\", min = 6, max = 4 }\n");
  EXPECT_NE(e.find("inline.toml:6: model.gain.max: must be > min (6), got 4"), std::string::npos)
      << e;
}

TEST(CampaignGrammar, KeyMissingFromTheBaseAndUnknownToTheScenarioIsAnError) {
  const std::string e = error_of(header() +
                                 "\n\"plant.thrust_scale\" = { dist = \"uniform\", min = 0.9, "
                                 "max = 1.1 }\n");
  EXPECT_NE(e.find("inline.toml:7: plant.thrust_scale: is not in the base scenario"),
            std::string::npos)
      << e;
}

TEST(CampaignGrammar, KeyMissingFromTheBaseButAcceptedByTheScenarioIsDispersed) {
  const Campaign c = parse_campaign(
      header() + "\"simulation.rk4_substeps\" = { dist = \"choice\", values = [2, 4] }\n", kFile);
  EXPECT_NO_THROW(hoclbf::io::precheck_campaign(c));
  const auto s = hoclbf::io::draw_sample(c, 0);
  EXPECT_TRUE(s.scenario["simulation"]["rk4_substeps"].is_integer());
}

TEST(CampaignGrammar, IndexBeyondTheBaseArrayIsAnError) {
  const std::string e =
      error_of(header() + "\"initial.x[2]\" = { dist = \"uniform\", min = 0, max = 1 }\n");
  EXPECT_NE(e.find("inline.toml:6: initial.x[2]: does not exist in the base scenario"),
            std::string::npos)
      << e;
}

TEST(CampaignGrammar, ValueTheScenarioRejectsNamesTheDispersionAndTheScenarioMessage) {
  const std::string e =
      error_of(header() + "\"simulation.dt\" = { dist = \"uniform\", min = -2, max = -1 }\n");
  EXPECT_NE(e.find("inline.toml:6: simulation.dt: the scenario rejects run 0's value"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("simulation.dt: must be > 0"), std::string::npos) << e;
}

TEST(CampaignGrammar, ZeroRunsIsAnError) {
  const std::string e = error_of(header("example1.toml", 0));
  EXPECT_NE(e.find("inline.toml:3: campaign.runs: must be >= 1, got 0"), std::string::npos) << e;
}

TEST(CampaignGrammar, UnknownSamplerKeyIsAnError) {
  const std::string e = error_of(header("rocket_glide_slope_60deg.toml") +
                                 "\"initial.q\" = { sampler = \"tilt\", angle_deg = { dist = "
                                 "\"uniform\", min = 0, max = 5 }, axis = 1 }\n");
  EXPECT_NE(e.find("inline.toml:6: initial.q.axis: is not a known key of [initial.q]"),
            std::string::npos)
      << e;
}

TEST(CampaignGrammar, ConeWithNoRoomInsideFailsWithTheRunIndex) {
  const std::string e = error_of(header("rocket_glide_slope_60deg.toml") + R"(
[dispersions."initial.r"]
sampler = "cone_position"
x = { dist = "uniform", min = 4.0, max = 5.0 }
y = { dist = "uniform", min = 4.0, max = 5.0 }
z = { dist = "uniform", min = 0.5, max = 1.0 }
cone_deg = 60.0
margin_deg = 5.0
max_attempts = 50
)");
  EXPECT_NE(e.find("inline.toml:7: initial.r: run 0: no position inside the 60 deg cone"),
            std::string::npos)
      << e;
}

TEST(CampaignSamples, SameSeedAndIndexGiveTheSameSampleInAnyOrder) {
  const Campaign c = parse_campaign(
      header() + "\"initial.x\" = { dist = \"normal\", mean = 1, std = 0.1 }\n", kFile);
  const auto a3 = hoclbf::io::draw_sample(c, 3);
  const auto a0 = hoclbf::io::draw_sample(c, 0);
  const auto b3 = hoclbf::io::draw_sample(c, 3);
  EXPECT_EQ(a3.values, b3.values);
  EXPECT_NE(a3.values, a0.values);
  EXPECT_EQ(a3.seed, hoclbf::io::run_seed(3, 3));
  EXPECT_EQ(a3.scenario["simulation"]["seed"].value<std::int64_t>(),
            static_cast<std::int64_t>(a3.seed));
  EXPECT_NE(hoclbf::io::run_seed(3, 3), hoclbf::io::run_seed(4, 3));
  EXPECT_LT(hoclbf::io::run_seed(3, 3), std::uint64_t{1} << 63);
}

TEST(CampaignSamples, DistributionsHaveTheirMomentsAndBounds) {
  const Campaign c = parse_campaign(header() + R"(
"model.gain" = { dist = "uniform", min = 2.0, max = 4.0 }
"model.growth" = { dist = "normal", mean = 10.0, std = 2.0 }
"model.rate" = { dist = "truncated_normal", mean = 20.0, std = 5.0, min = 18.0, max = 30.0 }
"simulation.rk4_substeps" = { dist = "choice", values = [1, 2, 3], weights = [1, 0, 3] }
)",
                                    kFile);
  const int n = 20000;
  double su = 0, sn = 0, sn2 = 0;
  int c1 = 0, c2 = 0;
  for (int i = 0; i < n; ++i) {
    const auto s = hoclbf::io::draw_sample(c, i);
    const double u = number(s, c, "model.gain"), g = number(s, c, "model.growth");
    const double t = number(s, c, "model.rate"), k = number(s, c, "simulation.rk4_substeps");
    ASSERT_GE(u, 2.0);
    ASSERT_LT(u, 4.0);
    ASSERT_GE(t, 18.0);
    ASSERT_LE(t, 30.0);
    su += u;
    sn += g;
    sn2 += g * g;
    c1 += k == 1.0;
    c2 += k == 2.0;
  }
  EXPECT_NEAR(su / n, 3.0, 0.02);  // σ_mean = (2/√12)/√n = 0.004
  EXPECT_NEAR(sn / n, 10.0, 0.06);
  EXPECT_NEAR(std::sqrt(sn2 / n - (sn / n) * (sn / n)), 2.0, 0.05);
  EXPECT_EQ(c2, 0);
  EXPECT_NEAR(static_cast<double>(c1) / n, 0.25, 0.015);
}

TEST(CampaignSamples, TiltVelocityAndConeSamplersAreConsistent) {
  const Campaign c = parse_campaign(header("rocket_glide_slope_60deg.toml") + R"(
[dispersions."initial.q"]
sampler = "tilt"
angle_deg = { dist = "uniform", min = 0.0, max = 15.0 }
[dispersions."initial.v"]
sampler = "inertial_velocity"
x = { dist = "uniform", min = -1.0, max = 1.0 }
y = { dist = "uniform", min = -1.0, max = 1.0 }
z = { dist = "uniform", min = -2.0, max = 0.0 }
[dispersions."initial.r"]
sampler = "cone_position"
x = { dist = "uniform", min = -5.0, max = 5.0 }
y = { dist = "uniform", min = -5.0, max = 5.0 }
z = { dist = "uniform", min = 3.0, max = 7.0 }
cone_deg = "model.glide_slope_deg"
margin_deg = 5.0
)",
                                    kFile);
  for (int i = 0; i < 200; ++i) {
    const auto s = hoclbf::io::draw_sample(c, i);
    Eigen::Vector4d q;
    Eigen::Vector3d vb, vi, r;
    for (int k = 0; k < 4; ++k) q(k) = number(s, c, "initial.q[" + std::to_string(k) + "]");
    for (int k = 0; k < 3; ++k) {
      vb(k) = number(s, c, "initial.v[" + std::to_string(k) + "]");
      vi(k) = number(s, c, "initial.v.inertial[" + std::to_string(k) + "]");
      r(k) = number(s, c, "initial.r[" + std::to_string(k) + "]");
    }
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_EQ(q(3), 0.0);  // horizontal axis
    EXPECT_NEAR(hoclbf::math::tilt_angle(q) * 180.0 / std::numbers::pi,
                number(s, c, "initial.q.tilt_deg"), 1e-9);
    EXPECT_LE(number(s, c, "initial.q.tilt_deg"), 15.0);
    EXPECT_LT((hoclbf::math::rotate(q, vb) - vi).norm(), 1e-12);  // C_IB v_B = v_I
    EXPECT_LE(std::atan2(r.head<2>().norm(), r(2)) * 180.0 / std::numbers::pi, 55.0 + 1e-12);
    EXPECT_GE(r(2), 3.0);
  }
}

TEST(CampaignStatistics, WilsonIntervalMatchesTheClosedForm) {
  // 8 of 10 at z = 1.96: [0.4902, 0.9433] (Wilson 1927; e.g. Agresti & Coull 1998, Table 1).
  const auto [lo, hi] = hoclbf::io::wilson_interval(8, 10);
  EXPECT_NEAR(lo, 0.4902, 1e-4);
  EXPECT_NEAR(hi, 0.9433, 1e-4);
  const auto [lo0, hi0] = hoclbf::io::wilson_interval(0, 20);
  EXPECT_EQ(lo0, 0.0);
  EXPECT_NEAR(hi0, 0.1611, 1e-4);
}

TEST(CampaignStatistics, PercentileInterpolatesLikeNumpy) {
  // numpy.percentile([1, 2, 3, 4, 10], [5, 50, 95]) = [1.2, 3, 8.8]
  const std::vector<double> v{10, 2, 4, 1, 3};
  EXPECT_NEAR(hoclbf::io::percentile(v, 5), 1.2, 1e-12);
  EXPECT_NEAR(hoclbf::io::percentile(v, 50), 3.0, 1e-12);
  EXPECT_NEAR(hoclbf::io::percentile(v, 95), 8.8, 1e-12);
  EXPECT_TRUE(std::isnan(hoclbf::io::percentile({}, 50)));
}

TEST(CampaignRunner, CsvIsTheSameForOneAndThreeThreads) {
  const Campaign c = parse_campaign(header("example1.toml", 5) + R"(
"initial.x" = { dist = "uniform", min = 0.5, max = 1.5 }
"simulation.t_max" = { dist = "uniform", min = 0.3, max = 0.5 }
)",
                                    kFile);
  std::atomic<bool> stop{false};
  const auto idx = hoclbf::io::all_indices(c);
  const auto one =
      hoclbf::io::run_campaign_threads(c, idx, 1, hoclbf::io::KeepRuns::None, stop, {});
  const auto three =
      hoclbf::io::run_campaign_threads(c, idx, 3, hoclbf::io::KeepRuns::None, stop, {});
  ASSERT_EQ(one.size(), 5u);
  EXPECT_EQ(hoclbf::io::campaign_csv(c, one), hoclbf::io::campaign_csv(c, three));
}

TEST(CampaignRunner, LaterRunRejectedByTheScenarioIsARowNamingTheRun) {
  const Campaign c =
      parse_campaign(header("example1.toml", 8) +
                         "\"simulation.dt\" = { dist = \"choice\", values = [0.01, -1.0] }\n"
                         "\"simulation.t_max\" = { dist = \"uniform\", min = 0.05, max = 0.1 }\n",
                     kFile);
  int rejected = 0, flown = 0;
  for (long i = 0; i < c.runs; ++i) {
    const double dt = number(hoclbf::io::draw_sample(c, i), c, "simulation.dt");
    const auto r = hoclbf::io::run_campaign_run(c, i, hoclbf::io::KeepRuns::None);
    if (dt < 0.0) {
      ++rejected;
      EXPECT_EQ(r.outcome, "rejected");
      EXPECT_EQ(r.reason.rfind("run " + std::to_string(i) + ": ", 0), 0u) << r.reason;
      EXPECT_NE(r.reason.find("simulation.dt: must be > 0"), std::string::npos) << r.reason;
    } else {
      ++flown;
      EXPECT_NE(r.outcome, "rejected") << r.reason;
    }
  }
  ASSERT_GT(rejected, 0);  // the seed gives both kinds among the 8 runs
  ASSERT_GT(flown, 0);
}

TEST(CampaignRunner, StopFlagSetBeforehandRunsNothing) {
  const Campaign c = parse_campaign(header(), kFile);
  std::atomic<bool> stop{true};
  EXPECT_TRUE(hoclbf::io::run_campaign_threads(c, hoclbf::io::all_indices(c), 2,
                                               hoclbf::io::KeepRuns::None, stop, {})
                  .empty());
}

}  // namespace
