// check_result_json FILE STATUS [OBJECTIVE]: exit 0 when FILE is valid JSON whose "status" is
// STATUS, whose "x" (for an infeasible status: "z") is a non-empty array of numbers and, when
// OBJECTIVE is given, whose
// "objective" is within 1e-6 * max(1, |OBJECTIVE|) of it. Used by run_cli.cmake.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::cerr << "usage: check_result_json FILE STATUS [OBJECTIVE]\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    std::cerr << argv[1] << ": not valid JSON: " << e.what() << "\n";
    return 1;
  }
  if (!j.is_object() || !j.contains("status") || j["status"] != argv[2]) {
    std::cerr << "status is " << (j.is_object() ? j.value("status", "(none)") : "(none)")
              << ", expected " << argv[2] << "\n";
    return 1;
  }
  // A solution carries x; a primal infeasibility certificate carries z (x is then null).
  const std::string status = argv[2];
  const char* vector = status.find("primal_infeasible") != std::string::npos ? "z" : "x";
  if (!j.contains(vector) || !j[vector].is_array() || j[vector].empty() ||
      !std::all_of(j[vector].begin(), j[vector].end(),
                   [](const auto& v) { return v.is_number(); })) {
    std::cerr << vector << " is missing, empty or not all numbers\n";
    return 1;
  }
  if (argc == 4) {
    const double expected = std::strtod(argv[3], nullptr);
    if (!j["objective"].is_number()) {
      std::cerr << "objective is not a number\n";
      return 1;
    }
    const double got = j["objective"].get<double>();
    if (!(std::abs(got - expected) <= 1e-6 * std::max(1.0, std::abs(expected)))) {
      std::cerr << "objective " << got << " differs from " << expected << "\n";
      return 1;
    }
  }
  return 0;
}
