#include "common/iac/params.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

namespace iac {
namespace {

using Result = std::optional<ParamError>;

Result Bad(std::string field, std::string reason) {
  return ParamError{std::move(field), std::move(reason)};
}

std::string Got(std::size_t v) { return ", got " + std::to_string(v); }

bool Known(ExpertKind k) {
  switch (k) {
    case ExpertKind::kNearestNeighbour:
    case ExpertKind::kKnn:
    case ExpertKind::kLwr:
      return true;
  }
  return false;
}

bool Known(PolicyKind k) {
  switch (k) {
    case PolicyKind::kIac:
    case PolicyKind::kMax:
    case PolicyKind::kRandom:
    case PolicyKind::kGlobalProgress:
    case PolicyKind::kQLearning:
      return true;
  }
  return false;
}

bool Known(SelectionRule k) {
  switch (k) {
    case SelectionRule::kArgmax:
    case SelectionRule::kProportional:
    case SelectionRule::kSoftmax:
      return true;
  }
  return false;
}

template <typename Enum>
Result UnknownValue(const char* field, Enum k) {
  if (Known(k)) return std::nullopt;
  return Bad(field, "unknown value " + std::to_string(static_cast<int>(k)));
}

// The doubles of PolicyParams, each finite.
Result NonFinitePolicy(const PolicyParams& p) {
  if (auto e = NonFinite("epsilon", p.epsilon)) return e;
  if (auto e = NonFinite("progress_weight", p.progress_weight)) return e;
  for (std::size_t i = 0; i < p.sensor_weights.size(); ++i) {
    if (auto e = NonFinite("sensor_weights[" + std::to_string(i) + "]", p.sensor_weights[i])) {
      return e;
    }
  }
  if (auto e = NonFinite("discount", p.discount)) return e;
  if (auto e = NonFinite("learning_rate", p.learning_rate)) return e;
  return NonFinite("temperature", p.temperature);
}

}  // namespace

void AssertValid(const std::optional<ParamError>& error, const char* what) {
  if (!error) return;
  std::fprintf(stderr, "iac: invalid %s.%s: %s\n", what, error->field.c_str(),
               error->reason.c_str());
  std::fflush(stderr);
  std::abort();
}

std::optional<ParamError> NonFinite(const std::string& field, double value) {
  if (std::isfinite(value)) return std::nullopt;
  return Bad(field, "must be a finite number");
}

std::string FormatParam(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", value);
  return buf;
}

std::optional<ParamError> Invalid(const ExpertParams& p) {
  if (auto e = UnknownValue("kind", p.kind)) return e;
  if (p.k < 1) return Bad("k", "must be at least 1");
  if (auto e = NonFinite("lwr_ridge", p.lwr_ridge)) return e;
  if (p.lwr_ridge < 0.0) return Bad("lwr_ridge", "must be >= 0");
  return std::nullopt;
}

std::optional<ParamError> Invalid(const RegionParams& p) {
  const std::size_t t = p.split_threshold;
  if (t < 2) return Bad("split_threshold", "must be at least 2" + Got(t));
  if (p.min_child_size < 1) return Bad("min_child_size", "must be at least 1");
  // A region splits at T + 1 exemplars, and each side keeps min_child_size:
  // 2 * min_child_size <= T + 1, written so that it cannot overflow.
  const std::size_t most = t / 2 + t % 2;
  if (p.min_child_size > most) {
    return Bad("min_child_size", "must be at most (split_threshold + 1) / 2 = " +
                                     std::to_string(most) + Got(p.min_child_size));
  }
  return std::nullopt;
}

std::optional<ParamError> Invalid(const ProgressParams& p) {
  if (p.smoothing > kMaxSmoothing) {
    return Bad("smoothing", "must be at most " + std::to_string(kMaxSmoothing) + Got(p.smoothing));
  }
  if (p.window < 1 || p.window > kMaxWindow) {
    return Bad("window", "must be in [1, " + std::to_string(kMaxWindow) + "]" + Got(p.window));
  }
  return std::nullopt;
}

std::optional<ParamError> Invalid(const PolicyParams& p) {
  if (auto e = UnknownValue("kind", p.kind)) return e;
  if (auto e = UnknownValue("selection", p.selection)) return e;
  if (auto e = NonFinitePolicy(p)) return e;
  if (!(p.epsilon >= 0.0 && p.epsilon <= 1.0)) {
    return Bad("epsilon", "must be in [0, 1], got " + FormatParam(p.epsilon));
  }
  if (p.candidates < 1 || p.candidates > kMaxCandidates) {
    return Bad("candidates",
               "must be in [1, " + std::to_string(kMaxCandidates) + "]" + Got(p.candidates));
  }
  if (p.global_memory < 1) return Bad("global_memory", "must be at least 1");
  if (!(p.temperature > 0.0)) {
    return Bad("temperature", "must be > 0, got " + FormatParam(p.temperature));
  }
  if (p.stale_halflife > kMaxStaleHalflife) {
    return Bad("stale_halflife",
               "must be at most " + std::to_string(kMaxStaleHalflife) + Got(p.stale_halflife));
  }
  if (!(p.discount >= 0.0 && p.discount < 1.0)) {
    return Bad("discount", "must be in [0, 1), got " + FormatParam(p.discount));
  }
  if (!(p.learning_rate > 0.0 && p.learning_rate <= 1.0)) {
    return Bad("learning_rate", "must be in (0, 1], got " + FormatParam(p.learning_rate));
  }
  return std::nullopt;
}

}  // namespace iac
