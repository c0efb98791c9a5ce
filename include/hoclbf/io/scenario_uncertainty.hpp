// hoclbf::io — the [disturbance] and [sensing] tables of a scenario file (docs/scenarios.md),
// read against the plant's layout: disturbance channels grouped by the prefix of their
// names ("F.x", "F.y", "F.z" → group "F"), state groups by name.
//
// Usage (the generic parser does this; a campaign may too):
//   TableReader dist = root.table("disturbance");
//   sc.uncertainty.disturbance = io::read_disturbance_table(dist, plant.layout(), "rocket6dof");
//   TableReader sens = root.table("sensing");
//   sc.uncertainty.sensing = io::read_sensing_table(sens, plant.layout());
//   io::build_uncertainty(sc);
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "hoclbf/io/scenario_reader.hpp"
#include "hoclbf/sim/plant.hpp"
#include "hoclbf/sim/uncertainty.hpp"

namespace hoclbf::io {

/// A group of disturbance channels: the channels whose names share the text before the
/// first '.' (a name without '.' is a group of its own).
struct ChannelGroup {
  std::string name;
  std::vector<int> channels;  ///< indices into layout.disturbance
};
std::vector<ChannelGroup> disturbance_groups(const std::vector<std::string>& channels);

/// [disturbance]: one sub-table per channel group, keys `constant` and `gust` (intensity,
/// time, sample_time). nullopt when the table is absent; every key read and finished.
std::optional<std::vector<sim::GaussMarkovDisturbance::Channel>> read_disturbance_table(
    TableReader& table, const sim::PlantLayout& layout, const std::string& model);

/// [sensing]: `noise` and `bias` by state group, `delay_steps`, `quaternion_groups`. nullopt
/// when the table is absent; every key read and finished.
std::optional<sim::NoisySensing::Settings> read_sensing_table(TableReader& table,
                                                              const sim::PlantLayout& layout);

}  // namespace hoclbf::io
