#include "hoclbf/math/integrators.hpp"

namespace hoclbf::math {

const char* to_string(IntegratorStatus status) noexcept {
  switch (status) {
    case IntegratorStatus::Success:
      return "success";
    case IntegratorStatus::NonFiniteState:
      return "non-finite state";
    case IntegratorStatus::StepSizeTooSmall:
      return "step size too small";
    case IntegratorStatus::MaxStepsExceeded:
      return "maximum number of steps exceeded";
    case IntegratorStatus::InvalidArgument:
      return "invalid argument";
    case IntegratorStatus::StoppedByObserver:
      return "stopped by observer";
  }
  return "unknown integrator status";
}

}  // namespace hoclbf::math
