// hoclbf::io — Monte Carlo campaigns (grammar, outputs and determinism: docs/campaigns.md)
//
// A campaign file names a base scenario and [dispersions] over its keys by TOML path
// ("initial.r[2]", "model.glide_slope_deg", "initial.omega"). Run i edits a copy of the base
// scenario's parsed table with the values drawn for i and builds the Scenario from that table
// (parse_scenario(const toml::table&, …)). Everything about run i depends only on (seed, i):
// its seed s_i = run_seed(seed, i) seeds the dispersion draws and is written to
// [simulation] seed, so results are the same for any thread or MPI rank count.
//
// Usage:
//   hoclbf::io::Campaign c = hoclbf::io::load_campaign("scenarios/campaign_dispersed.toml");
//   hoclbf::io::precheck_campaign(c);                     // every error before any run
//   std::atomic<bool> stop{false};
//   auto rows = hoclbf::io::run_campaign_threads(c, hoclbf::io::all_indices(c), 2,
//                                                hoclbf::io::KeepRuns::Failed, stop, {});
//   hoclbf::io::prepare_campaign_dir("results/x");          // before the runs
//   hoclbf::io::write_campaign_outputs("results/x", c, rows, {});
#pragma once

#include <toml++/toml.h>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "hoclbf/io/output_folder.hpp"

namespace hoclbf::io {

/// A bad campaign file or sample; what() is "FILE:LINE: KEY: message" (or "run I: …").
class CampaignError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Which runs leave runs/<index>/{run.csv,summary.json}.
enum class KeepRuns : std::uint8_t { None, Failed, All };
KeepRuns parse_keep_runs(const std::string& text);  ///< "none" | "failed" | "all"
std::string_view to_string(KeepRuns keep) noexcept;

/// SCvx in a rocket campaign (docs/campaigns.md §SCvx): off; viability of every start
/// (io/campaign_scvx.hpp); viability and the SCvx plan flown open loop through the run's plant.
enum class ScvxMode : std::uint8_t { Off, Viability, OpenLoop };
ScvxMode parse_scvx_mode(const std::string& text);  ///< "off" | "viability" | "open_loop"
std::string_view to_string(ScvxMode mode) noexcept;

/// One scalar distribution.
struct Distribution {
  enum class Kind : std::uint8_t { Uniform, Normal, TruncatedNormal, Choice };
  Kind kind = Kind::Uniform;
  double min = 0.0, max = 0.0, mean = 0.0, std = 0.0;
  std::vector<double> numbers;       ///< choice among numbers
  std::vector<std::string> strings;  ///< … or among strings
  bool integers = false;             ///< every numeric choice is a TOML integer
  std::vector<double> cumulative;    ///< choice: normalised cumulative weights
};

/// A TOML path into the scenario: "initial.r[2]" = {"initial", "r"} + index 2.
struct KeyPath {
  std::vector<std::string> segments;
  int index = -1;  ///< −1: the whole key
  std::string text;
};

struct Dispersion {
  enum class Kind : std::uint8_t { Scalar, Tilt, ConePosition, InertialVelocity };
  Kind kind = Kind::Scalar;
  KeyPath key;
  int line = 0;          ///< in the campaign file
  Distribution dist;     ///< Scalar; Tilt: the angle [deg]
  Distribution x, y, z;  ///< ConePosition, InertialVelocity: components
  // ConePosition
  double cone_deg = 0.0;
  KeyPath cone_key;  ///< when the half-angle is read from the sampled scenario
  double margin_deg = 0.0;
  double apex[3] = {0.0, 0.0, 0.0};
  int max_attempts = 1000;
  // InertialVelocity: the attitude key whose (sampled) quaternion turns v_I into v_B; empty:
  // the key is inertial and is written as drawn.
  KeyPath attitude;
  std::vector<std::string> columns;  ///< the campaign.csv columns this dispersion fills
};

struct Campaign {
  std::string file;           ///< the campaign file, as given
  std::string name;           ///< [campaign] name (default: the file's stem)
  std::string scenario_file;  ///< the base scenario (resolved against the file)
  toml::table base;           ///< its parsed document
  long runs = 0;              ///< [campaign] runs (≥ 1)
  std::uint64_t seed = 0;     ///< [campaign] seed
  std::string out_dir;        ///< [campaign] out (default results/<name>)
  KeepRuns keep_runs = KeepRuns::Failed;
  ScvxMode scvx = ScvxMode::Off;        ///< [campaign] scvx
  int scvx_line = 0;                    ///< its line (0: default or --scvx)
  int scvx_nodes = 50;                  ///< [campaign] scvx_nodes: SCvx's K
  std::vector<Dispersion> dispersions;  ///< in the order they are applied
  std::vector<std::string> columns;     ///< every dispersed value column, in order
};

/// The most runs a campaign may have (each one is a whole closed-loop run; the precheck draws
/// every sample before the first run starts).
inline constexpr long kMaxCampaignRuns = 1000000;

/// Reads and validates a campaign file and its base scenario's TOML (not yet the scenario's
/// meaning: precheck_campaign). Throws CampaignError.
Campaign load_campaign(const std::filesystem::path& file);
/// The same from text; `file` names it in messages and resolves the scenario path.
Campaign parse_campaign(std::string_view text, const std::string& file);

/// s_i = sim::derive_seed(seed, i) with the top bit cleared (a TOML integer).
std::uint64_t run_seed(std::uint64_t seed, long index);

/// The values drawn for one run: the base table with every dispersion applied (and
/// simulation.seed = s_i) and the campaign.csv cells, one per Campaign::columns entry.
struct Sample {
  std::uint64_t seed = 0;
  toml::table scenario;
  std::vector<std::string> values;
};
/// Draws run `index`'s sample. Throws CampaignError "FILE:LINE: KEY: run I: …" when a
/// sampler cannot produce a value (e.g. no point inside the cone within max_attempts).
Sample draw_sample(const Campaign& c, long index);

/// Every error before a run starts: draws every run's sample (sampler errors name the run),
/// builds run 0's scenario (a rejected value is reported at the dispersion's line; a key the
/// base file lacks and the scenario does not accept is an error there too); with scvx on, the
/// base scenario must be a rocket6dof one.
void precheck_campaign(const Campaign& c);

/// One row of campaign.csv.
struct RunResult {
  long index = 0;
  std::uint64_t seed = 0;
  std::vector<std::string> values;
  std::string outcome;  ///< sim::to_string(outcome), or "rejected" (the scenario parser said no)
  bool safe = false;    ///< landed/converged and no safety function < 0 anywhere
  std::string reason;
  double first_failure_time = 0.0;  ///< NaN: none
  std::string first_failure_status, first_failure_message;
  double final_time = 0.0, fuel = 0.0, landing_error = 0.0, touchdown_speed = 0.0;
  double landing_x = 0.0, landing_y = 0.0;            ///< (r − r_f)_xy at the end (rocket)
  std::vector<std::string> safety;                    ///< safety function names …
  std::vector<double> min_at_steps, min_at_substeps;  ///< … and their worst values
  /// Control steps; whose program was infeasible; not ok/reduced_accuracy; whose input came
  /// from the law's fallback chain (policy law_fallback); from the loop's failure policy.
  long steps = 0, infeasible_steps = 0, failed_steps = 0, fallback_steps = 0, policy_steps = 0;
  // SCvx (ScvxMode ≠ Off; docs/campaigns.md §SCvx). scvx_status empty: not computed.
  std::string scvx_status;
  bool viable = false;
  int scvx_iterations = 0;
  /// The SCvx whose result the row reports (rocket_scvx_viability_either): "penalty" or
  /// "augmented_lagrangian".
  std::string scvx_method;
  double scvx_t_f = 0.0, scvx_fuel = 0.0, scvx_worst_margin = 0.0, scvx_terminal_error = 0.0;
  std::string scvx_worst_constraint;
  double scvx_nu = 0.0;           ///< ‖ν‖₁ of SCvx's last iterate
  double scvx_node_margin = 0.0;  ///< worst margin of the re-integration at the nodes
  double scvx_time_s = 0.0;       ///< wall time (summary.json execution only: not deterministic)
  // The SCvx plan flown open loop (ScvxMode::OpenLoop). open_loop_outcome empty: not flown;
  // "no_plan": SCvx did not converge.
  std::string open_loop_outcome;
  bool open_loop_safe = false;
  double open_loop_t_f = 0.0, open_loop_fuel = 0.0, open_loop_landing_error = 0.0,
         open_loop_touchdown_speed = 0.0;
  double open_loop_min_h = 0.0;      ///< worst safety margin (steps and sub-steps)
  std::string open_loop_violated;    ///< the safety functions < 0, ';'-separated
  std::string open_loop_reason;      ///< the playback's outcome reason
  std::string run_csv, run_summary;  ///< per-run files, when kept
};
nlohmann::json to_json(const RunResult& r);
RunResult run_result_from_json(const nlohmann::json& j);

/// Runs run `index` (draws its sample, builds its scenario, flies it). Never throws for a
/// scenario the parser rejects (outcome "rejected", the message in reason).
RunResult run_campaign_run(const Campaign& c, long index, KeepRuns keep);

/// 0 … runs−1.
std::vector<long> all_indices(const Campaign& c);
/// Runs the given indices on `threads` workers (each pulls the next index from an atomic
/// counter and builds its own scenario; nothing mutable is shared). Stops dispatching once
/// `stop` is set. `progress(done, safe)` is called from the calling thread about every
/// 0.2 s and once at the end (may be empty). Returns the finished runs sorted by index.
std::vector<RunResult> run_campaign_threads(const Campaign& c, const std::vector<long>& indices,
                                            int threads, KeepRuns keep,
                                            const std::atomic<bool>& stop,
                                            const std::function<void(long, long)>& progress);

/// Header + rows (sorted by index) of campaign.csv.
std::string campaign_csv(const Campaign& c, const std::vector<RunResult>& rows);

/// How the campaign was executed (summary.json "execution"; not part of campaign.csv).
struct CampaignExecution {
  long total = 0;  ///< runs asked for (0: Campaign::runs)
  bool interrupted = false;
  int threads = 1, ranks = 1;
  double wall_time_s = 0.0;
  KeepRuns keep_runs = KeepRuns::Failed;
};
nlohmann::json campaign_summary(const Campaign& c, const std::vector<RunResult>& rows,
                                const CampaignExecution& exec);

/// The Wilson score interval of k successes in n trials at z (95 %: 1.959964).
std::pair<double, double> wilson_interval(long k, long n, double z = 1.959963984540054);
/// Percentile p ∈ [0, 100] of values by linear interpolation between order statistics
/// (numpy's default); NaN for none.
double percentile(std::vector<double> values, double p);

/// What a campaign's folder holds: campaign.csv, summary.json, runs/ and the plot script's
/// campaign_*.png.
const OutputKind& campaign_output_kind();
/// Checks `dir` before the runs (io::check_output_folder with campaign_output_kind()): refuses
/// (CampaignError) a path that is not a folder and, unless `force`, a folder that holds
/// anything but a campaign's own files; creates its parent and probes that it is writable.
/// Nothing is removed yet: the old folder stays until write_campaign_outputs replaces it.
void prepare_campaign_dir(const std::filesystem::path& dir, bool force = false);
/// Replaces `dir`, as one unit, by a folder holding runs/<index>/ for the kept runs,
/// campaign.csv and summary.json (io::write_output_folder).
void write_campaign_outputs(const std::filesystem::path& dir, const Campaign& c,
                            const std::vector<RunResult>& rows, const CampaignExecution& exec,
                            bool force = false);

}  // namespace hoclbf::io
