// Shared by the reader and the writer of conic problem files (docs/conic-json.md): the
// format tag, the table of Settings members a file may override, and the spellings of cone
// types. One table for both directions keeps them agreeing on every name.
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "hoclbf/conic/solver.hpp"

namespace hoclbf::io::conic_json_detail {

using conic::Settings;

inline constexpr std::string_view kFormat = "hoclbf.conic/1";

// Every Settings member a file may override, by the key used in files.
struct DoubleSetting {
  const char* key;
  double Settings::*member;
};
struct IntSetting {
  const char* key;
  int Settings::*member;
  int min_value;
};
struct BoolSetting {
  const char* key;
  bool Settings::*member;
};

inline constexpr std::array kDoubleSettings{
    DoubleSetting{"time_limit_s", &Settings::time_limit_s},
    DoubleSetting{"tol_gap_abs", &Settings::tol_gap_abs},
    DoubleSetting{"tol_gap_rel", &Settings::tol_gap_rel},
    DoubleSetting{"tol_feas", &Settings::tol_feas},
    DoubleSetting{"tol_infeas_abs", &Settings::tol_infeas_abs},
    DoubleSetting{"tol_infeas_rel", &Settings::tol_infeas_rel},
    DoubleSetting{"tol_ktratio", &Settings::tol_ktratio},
    DoubleSetting{"reduced_tol_gap_abs", &Settings::reduced_tol_gap_abs},
    DoubleSetting{"reduced_tol_gap_rel", &Settings::reduced_tol_gap_rel},
    DoubleSetting{"reduced_tol_feas", &Settings::reduced_tol_feas},
    DoubleSetting{"reduced_tol_infeas_abs", &Settings::reduced_tol_infeas_abs},
    DoubleSetting{"reduced_tol_infeas_rel", &Settings::reduced_tol_infeas_rel},
    DoubleSetting{"reduced_tol_ktratio", &Settings::reduced_tol_ktratio},
    DoubleSetting{"max_step_fraction", &Settings::max_step_fraction},
    DoubleSetting{"min_terminate_step_length", &Settings::min_terminate_step_length},
    DoubleSetting{"equilibrate_min_scaling", &Settings::equilibrate_min_scaling},
    DoubleSetting{"equilibrate_max_scaling", &Settings::equilibrate_max_scaling},
    DoubleSetting{"static_regularization_constant", &Settings::static_regularization_constant},
    DoubleSetting{"static_regularization_proportional",
                  &Settings::static_regularization_proportional},
    DoubleSetting{"dynamic_regularization_eps", &Settings::dynamic_regularization_eps},
    DoubleSetting{"dynamic_regularization_delta", &Settings::dynamic_regularization_delta},
    DoubleSetting{"iterative_refinement_reltol", &Settings::iterative_refinement_reltol},
    DoubleSetting{"iterative_refinement_abstol", &Settings::iterative_refinement_abstol},
    DoubleSetting{"iterative_refinement_stop_ratio", &Settings::iterative_refinement_stop_ratio},
    DoubleSetting{"iterative_refinement_mu_fraction", &Settings::iterative_refinement_mu_fraction},
    DoubleSetting{"equilibrate_tolerance", &Settings::equilibrate_tolerance},
};
inline constexpr std::array kIntSettings{
    IntSetting{"max_iter", &Settings::max_iter, 0},
    IntSetting{"verbose", &Settings::verbose, 0},
    IntSetting{"equilibrate_max_iter", &Settings::equilibrate_max_iter, 0},
    IntSetting{"iterative_refinement_max_iter", &Settings::iterative_refinement_max_iter, 0},
    IntSetting{"dense_max_size", &Settings::dense_max_size, 0},
};
inline constexpr std::array kBoolSettings{
    BoolSetting{"equilibrate", &Settings::equilibrate},
    BoolSetting{"static_regularization", &Settings::static_regularization},
    BoolSetting{"dynamic_regularization", &Settings::dynamic_regularization},
    BoolSetting{"iterative_refinement", &Settings::iterative_refinement},
};

inline std::string_view cone_type_name(conic::ConeType type) {
  switch (type) {
    case conic::ConeType::Zero:
      return "zero";
    case conic::ConeType::Nonnegative:
      return "nonnegative";
    case conic::ConeType::SecondOrder:
      return "soc";
  }
  return "?";
}

/// "field[i]", the name of an entry in messages.
inline std::string indexed(std::string_view field, std::size_t i) {
  return std::string(field) + "[" + std::to_string(i) + "]";
}

}  // namespace hoclbf::io::conic_json_detail
