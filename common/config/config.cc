#include "common/config/config.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <utility>

#include "common/config/experiment.pb.h"

namespace iac {
namespace {

namespace pb = google::protobuf;
using Json = nlohmann::ordered_json;

// Ranges that are not the worlds' own (docs/configuration.md).
constexpr std::uint32_t kMaxRuns = 1024;
constexpr std::size_t kMaxSmoothing = 100000;
constexpr std::size_t kMaxWindow = 100000;
constexpr std::size_t kMaxCandidates = 1000000;
constexpr std::size_t kMaxStaleHalflife = 100000000;

[[noreturn]] void Fail(const std::string& field, const std::string& reason) {
  throw ConfigError(field, reason);
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string Join(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

// ---------------------------------------------------------------------------
// Enums.

config::Expert::Kind ToProto(ExpertKind k) {
  switch (k) {
    case ExpertKind::kNearestNeighbour:
      return config::Expert::NEAREST_NEIGHBOUR;
    case ExpertKind::kKnn:
      return config::Expert::KNN;
    case ExpertKind::kLwr:
      return config::Expert::LWR;
  }
  Fail("expert.kind", "unknown value " + std::to_string(static_cast<int>(k)));
}

config::Policy::Kind ToProto(PolicyKind k) {
  switch (k) {
    case PolicyKind::kIac:
      return config::Policy::IAC;
    case PolicyKind::kMax:
      return config::Policy::MAX;
    case PolicyKind::kRandom:
      return config::Policy::RANDOM;
    case PolicyKind::kGlobalProgress:
      return config::Policy::GLOBAL_PROGRESS;
  }
  Fail("policy.kind", "unknown value " + std::to_string(static_cast<int>(k)));
}

config::Policy::Selection ToProto(SelectionRule k) {
  switch (k) {
    case SelectionRule::kArgmax:
      return config::Policy::ARGMAX;
    case SelectionRule::kProportional:
      return config::Policy::PROPORTIONAL;
    case SelectionRule::kSoftmax:
      return config::Policy::SOFTMAX;
  }
  Fail("policy.selection", "unknown value " + std::to_string(static_cast<int>(k)));
}

void FromProto(config::Policy::Selection k, SelectionRule& out) {
  switch (k) {
    case config::Policy::SELECTION_UNSPECIFIED:
      return;
    case config::Policy::ARGMAX:
      out = SelectionRule::kArgmax;
      return;
    case config::Policy::PROPORTIONAL:
      out = SelectionRule::kProportional;
      return;
    case config::Policy::SOFTMAX:
      out = SelectionRule::kSoftmax;
      return;
    default:
      break;
  }
  Fail("policy.selection", "unknown value " + std::to_string(static_cast<int>(k)));
}

// Leaves `out` (the struct's default) alone for KIND_UNSPECIFIED.
void FromProto(config::Expert::Kind k, ExpertKind& out) {
  switch (k) {
    case config::Expert::KIND_UNSPECIFIED:
      return;
    case config::Expert::NEAREST_NEIGHBOUR:
      out = ExpertKind::kNearestNeighbour;
      return;
    case config::Expert::KNN:
      out = ExpertKind::kKnn;
      return;
    case config::Expert::LWR:
      out = ExpertKind::kLwr;
      return;
    default:
      break;  // proto3 enums are open: any number parses
  }
  Fail("expert.kind", "unknown value " + std::to_string(static_cast<int>(k)));
}

void FromProto(config::Policy::Kind k, PolicyKind& out) {
  switch (k) {
    case config::Policy::KIND_UNSPECIFIED:
      return;
    case config::Policy::IAC:
      out = PolicyKind::kIac;
      return;
    case config::Policy::MAX:
      out = PolicyKind::kMax;
      return;
    case config::Policy::RANDOM:
      out = PolicyKind::kRandom;
      return;
    case config::Policy::GLOBAL_PROGRESS:
      out = PolicyKind::kGlobalProgress;
      return;
    default:
      break;
  }
  Fail("policy.kind", "unknown value " + std::to_string(static_cast<int>(k)));
}

// ---------------------------------------------------------------------------
// Descriptor helpers.

// The field at a JSON path such as "policy.sensor_weights[2]", or null.
const pb::FieldDescriptor* FindField(const std::string& path) {
  const pb::Descriptor* msg = config::ExperimentConfig::descriptor();
  const pb::FieldDescriptor* field = nullptr;
  std::size_t begin = 0;
  while (begin <= path.size()) {
    std::size_t end = path.find('.', begin);
    if (end == std::string::npos) end = path.size();
    std::string name = path.substr(begin, end - begin);
    if (const auto bracket = name.find('['); bracket != std::string::npos) {
      name.resize(bracket);
    }
    if (msg == nullptr) return nullptr;
    field = msg->FindFieldByName(name);
    if (field == nullptr) return nullptr;
    msg = field->message_type();
    begin = end + 1;
  }
  return field;
}

// Turns protobuf's JSON status message into a ConfigError naming the field.
// Protobuf 3.21 writes "(a.b) c: Cannot find field." for an unknown field c of
// a.b, "c: Cannot find field." at the top level, and "(a.b): invalid value ..."
// for an ill-typed value.
[[noreturn]] void FailFromStatus(const std::string& message) {
  std::string rest = message;
  std::string path;
  if (!rest.empty() && rest.front() == '(') {
    const auto close = rest.find(')');
    if (close != std::string::npos) {
      path = rest.substr(1, close - 1);
      rest = rest.substr(close + 1);
      while (!rest.empty() && rest.front() == ' ') rest.erase(0, 1);
    }
  }
  std::string reason = rest;
  // "(a): invalid value Starting an object on a scalar field for type b".
  static constexpr std::string_view kObjectOnScalar =
      "Starting an object on a scalar field for type ";
  if (const auto at = rest.find(kObjectOnScalar); at != std::string::npos) {
    const std::string name = rest.substr(at + kObjectOnScalar.size());
    if (path != name && !path.ends_with("." + name)) path = Join(path, name);
    Fail(path, "expected a value, got an object");
  }
  const auto colon = rest.find(": ");
  if (colon != std::string::npos) {
    const std::string head = rest.substr(0, colon);
    if (head.find_first_of(" \n\"") == std::string::npos) {
      path = head.empty() ? path : Join(path, head);
      reason = rest.substr(colon + 2);
    }
  }
  if (reason.find("Cannot find field") != std::string::npos) {
    reason = "unknown field";
  } else if (reason.find("already set") != std::string::npos) {
    reason = "duplicate key";
  } else if (path.empty() && reason.find("Root element") != std::string::npos) {
    reason = "the config must be a JSON object";
  } else if (path.empty()) {
    reason = "invalid JSON: " + reason;
  } else if (const auto* f = FindField(path);
             f != nullptr && f->type() == pb::FieldDescriptor::TYPE_ENUM) {
    std::string values;
    for (int i = 1; i < f->enum_type()->value_count(); ++i) {
      values += (i > 1 ? ", " : "") + f->enum_type()->value(i)->name();
    }
    const auto quoted = reason.find('"');
    const auto end = quoted == std::string::npos ? quoted : reason.find('"', quoted + 1);
    const std::string got = end == std::string::npos ? std::string("this value")
                                                     : reason.substr(quoted, end - quoted + 1);
    reason = "unknown value " + got + " (expected one of " + values + ")";
  }
  Fail(path, reason);
}

// Parses `text` with nlohmann::json, refusing duplicate keys (which protobuf
// accepts for some fields and nlohmann silently drops), naming their path.
// `source` ("config file ...") prefixes the reasons, if not empty.
Json ParseStrict(std::string_view text, const std::string& source) {
  const std::string in = source.empty() ? std::string() : source + ": ";
  struct Frame {
    bool object;
    std::set<std::string> keys;
    std::string key;        // member being parsed (objects)
    std::size_t index = 0;  // elements begun so far (arrays)
  };
  std::vector<Frame> frames;
  const auto path = [&frames]() {
    std::string p;
    for (const Frame& f : frames) {
      if (f.object) {
        p = Join(p, f.key);
      } else {
        p += "[" + std::to_string(f.index - 1) + "]";
      }
    }
    return p;
  };
  const auto begin_element = [&frames]() {
    if (!frames.empty() && !frames.back().object) ++frames.back().index;
  };
  Json::parser_callback_t callback = [&](int /*depth*/, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start:
        begin_element();
        frames.push_back({true, {}, {}, 0});
        break;
      case Json::parse_event_t::array_start:
        begin_element();
        frames.push_back({false, {}, {}, 0});
        break;
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        if (!frames.empty()) frames.pop_back();
        break;
      case Json::parse_event_t::key: {
        std::string key = parsed.get<std::string>();
        if (!frames.back().keys.insert(key).second) {
          frames.back().key = std::move(key);
          Fail(path(), in + "duplicate key");
        }
        frames.back().key = std::move(key);
        break;
      }
      case Json::parse_event_t::value:
        begin_element();
        break;
    }
    return true;
  };
  try {
    return Json::parse(text.begin(), text.end(), callback);
  } catch (const Json::exception& e) {
    Fail("", in + "invalid JSON: " + e.what());
  }
}

// Rewrites protobuf's printed JSON: fields in declaration order, and 64-bit
// integers (which proto3 JSON quotes) as numbers.
Json Normalise(const pb::Descriptor& msg, const Json& in) {
  Json out = Json::object();
  for (int i = 0; i < msg.field_count(); ++i) {
    const pb::FieldDescriptor& f = *msg.field(i);
    const auto it = in.find(f.name());
    if (it == in.end()) continue;
    const auto convert = [&f](const Json& v) -> Json {
      if (v.is_string()) {
        switch (f.type()) {
          case pb::FieldDescriptor::TYPE_UINT64:
          case pb::FieldDescriptor::TYPE_FIXED64:
            return std::stoull(v.get<std::string>());
          case pb::FieldDescriptor::TYPE_INT64:
          case pb::FieldDescriptor::TYPE_SINT64:
          case pb::FieldDescriptor::TYPE_SFIXED64:
            return std::stoll(v.get<std::string>());
          default:
            break;
        }
      }
      return v;
    };
    if (f.message_type() != nullptr && it->is_object()) {
      out[f.name()] = Normalise(*f.message_type(), *it);
    } else if (it->is_array()) {
      Json a = Json::array();
      for (const Json& v : *it) a.push_back(convert(v));
      out[f.name()] = std::move(a);
    } else {
      out[f.name()] = convert(*it);
    }
  }
  return out;
}

// Every double of the message, named by its JSON path, must be finite.
void CheckFinite(const pb::Message& m, const std::string& prefix) {
  const pb::Descriptor& d = *m.GetDescriptor();
  const pb::Reflection& r = *m.GetReflection();
  for (int i = 0; i < d.field_count(); ++i) {
    const pb::FieldDescriptor& f = *d.field(i);
    const std::string name = Join(prefix, f.name());
    if (f.is_repeated()) {
      const int n = r.FieldSize(m, &f);
      for (int j = 0; j < n; ++j) {
        const std::string item = name + "[" + std::to_string(j) + "]";
        if (f.cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE &&
            !std::isfinite(r.GetRepeatedDouble(m, &f, j))) {
          Fail(item, "must be a finite number");
        }
        if (f.cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
          CheckFinite(r.GetRepeatedMessage(m, &f, j), item);
        }
      }
    } else if (f.cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE) {
      if (!std::isfinite(r.GetDouble(m, &f))) Fail(name, "must be a finite number");
    } else if (f.cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (r.HasField(m, &f)) CheckFinite(r.GetMessage(m, &f), name);
    }
  }
}

// Builds a world, turning its std::invalid_argument ("field ...",
// "field: ...", either perhaps already prefixed "<prefix>.") into a
// ConfigError on "<prefix>.field".
template <typename W, typename P>
std::unique_ptr<World> Construct(const P& params, const std::string& prefix,
                                 const pb::Descriptor& schema) {
  try {
    return std::make_unique<W>(params);
  } catch (const std::exception& e) {
    std::string message = e.what();
    if (message.starts_with(prefix + ".")) message.erase(0, prefix.size() + 1);
    const auto end = message.find_first_of(": ");
    const std::string head = message.substr(0, end);
    if (end != std::string::npos && schema.FindFieldByName(head) != nullptr) {
      std::string reason = message.substr(end);
      while (!reason.empty() && (reason.front() == ':' || reason.front() == ' ')) {
        reason.erase(0, 1);
      }
      Fail(prefix + "." + head, reason);
    }
    Fail(prefix, message);
  }
}

std::string ReadFile(const std::filesystem::path& file) {
  const std::string name = "config file \"" + file.string() + "\"";
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    Fail("", "cannot read " + name + ": it is a directory");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) Fail("", "cannot read " + name + ": " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) Fail("", "cannot read " + name + ": " + std::strerror(errno));
  return text.str();
}

// Applies one "a.b.c=value" override onto `root`.
void ApplyOverride(Json& root, const std::string& override_text) {
  const std::string quoted = "override \"" + override_text + "\"";
  const auto eq = override_text.find('=');
  if (eq == std::string::npos) Fail("", quoted + ": expected <field>=<value>");
  const std::string path = override_text.substr(0, eq);
  const std::string value = override_text.substr(eq + 1);
  std::vector<std::string> keys;
  for (std::size_t begin = 0;;) {
    const auto dot = path.find('.', begin);
    keys.push_back(path.substr(begin, dot == std::string::npos ? dot : dot - begin));
    if (keys.back().empty()) Fail("", quoted + ": empty field name in \"" + path + "\"");
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }
  Json* node = &root;
  std::string walked;
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    walked = Join(walked, keys[i]);
    if (const auto* f = FindField(walked); f != nullptr && f->message_type() == nullptr) {
      Fail(walked, quoted + ": is a " + std::string(f->type_name()) +
                       " field, not an object, so it has no field \"" + keys[i + 1] + "\"");
    }
    Json& child = (*node)[keys[i]];  // inserts null if absent
    if (child.is_null()) child = Json::object();
    if (!child.is_object()) {
      Fail(walked, quoted + ": is a " + std::string(child.type_name()) +
                       ", not an object, so it has no field \"" + keys[i + 1] + "\"");
    }
    node = &child;
  }
  Json parsed = Json::parse(value, nullptr, /*allow_exceptions=*/false);
  const pb::FieldDescriptor* field = FindField(path);
  const bool string_field = field != nullptr && field->type() == pb::FieldDescriptor::TYPE_STRING;
  if (parsed.is_discarded() || (string_field && !parsed.is_string())) {
    parsed = value;  // not JSON (KNN, playground), or the text of a string field
  }
  (*node)[keys.back()] = std::move(parsed);
}

}  // namespace

// ---------------------------------------------------------------------------

config::ExperimentConfig ToProto(const Experiment& e) {
  config::ExperimentConfig p;
  p.set_world(e.world);
  {
    auto& t = *p.mutable_toy_room();
    t.set_unlearnable_share(e.toy_room.unlearnable_share);
    t.set_max_distance(e.toy_room.max_distance);
    t.set_step_length(e.toy_room.step_length);
    t.set_turn_angle(e.toy_room.turn_angle);
    t.set_sensor_noise(e.toy_room.sensor_noise);
  }
  {
    auto& g = *p.mutable_playground();
    const PlaygroundParams& q = e.playground;
    g.set_bitable_pan(q.bitable_pan);
    g.set_bitable_tilt(q.bitable_tilt);
    g.set_bashable_pan(q.bashable_pan);
    g.set_bashable_tilt(q.bashable_tilt);
    g.set_gaze_radius(q.gaze_radius);
    g.set_bite_depth(q.bite_depth);
    g.set_bite_tolerance(q.bite_tolerance);
    g.set_bash_angle(q.bash_angle);
    g.set_bash_tolerance(q.bash_tolerance);
    g.set_bash_min_strength(q.bash_min_strength);
    g.set_spontaneous_oscillation(q.spontaneous_oscillation);
  }
  {
    auto& x = *p.mutable_expert();
    x.set_kind(ToProto(e.expert.kind));
    x.set_k(e.expert.k);
    x.set_lwr_ridge(e.expert.lwr_ridge);
    x.set_monolithic(e.expert.monolithic);
  }
  p.mutable_regions()->set_split_threshold(e.regions.split_threshold);
  p.mutable_regions()->set_min_child_size(e.regions.min_child_size);
  p.mutable_progress()->set_smoothing(e.progress.smoothing);
  p.mutable_progress()->set_window(e.progress.window);
  {
    auto& y = *p.mutable_policy();
    y.set_kind(ToProto(e.policy.kind));
    y.set_epsilon(e.policy.epsilon);
    y.set_candidates(e.policy.candidates);
    y.set_absolute_progress(e.policy.absolute_progress);
    y.set_progress_weight(e.policy.progress_weight);
    for (const double w : e.policy.sensor_weights) y.add_sensor_weights(w);
    y.set_global_memory(e.policy.global_memory);
    y.set_selection(ToProto(e.policy.selection));
    y.set_temperature(e.policy.temperature);
    y.set_stale_halflife(e.policy.stale_halflife);
  }
  p.set_steps(e.steps);
  p.set_seed(e.seed);
  p.set_runs(e.runs);
  p.set_output(e.output);
  p.set_run_id(e.run_id);
  return p;
}

Experiment FromProto(const config::ExperimentConfig& p) {
  Experiment e;
  if (p.has_world()) e.world = p.world();
  if (p.has_toy_room()) {
    const auto& t = p.toy_room();
    ToyRoomParams& q = e.toy_room;
    if (t.has_unlearnable_share()) q.unlearnable_share = t.unlearnable_share();
    if (t.has_max_distance()) q.max_distance = t.max_distance();
    if (t.has_step_length()) q.step_length = t.step_length();
    if (t.has_turn_angle()) q.turn_angle = t.turn_angle();
    if (t.has_sensor_noise()) q.sensor_noise = t.sensor_noise();
  }
  if (p.has_playground()) {
    const auto& g = p.playground();
    PlaygroundParams& q = e.playground;
    if (g.has_bitable_pan()) q.bitable_pan = g.bitable_pan();
    if (g.has_bitable_tilt()) q.bitable_tilt = g.bitable_tilt();
    if (g.has_bashable_pan()) q.bashable_pan = g.bashable_pan();
    if (g.has_bashable_tilt()) q.bashable_tilt = g.bashable_tilt();
    if (g.has_gaze_radius()) q.gaze_radius = g.gaze_radius();
    if (g.has_bite_depth()) q.bite_depth = g.bite_depth();
    if (g.has_bite_tolerance()) q.bite_tolerance = g.bite_tolerance();
    if (g.has_bash_angle()) q.bash_angle = g.bash_angle();
    if (g.has_bash_tolerance()) q.bash_tolerance = g.bash_tolerance();
    if (g.has_bash_min_strength()) q.bash_min_strength = g.bash_min_strength();
    if (g.has_spontaneous_oscillation()) {
      q.spontaneous_oscillation = g.spontaneous_oscillation();
    }
  }
  if (p.has_expert()) {
    const auto& x = p.expert();
    FromProto(x.kind(), e.expert.kind);
    if (x.has_k()) e.expert.k = static_cast<std::size_t>(x.k());
    if (x.has_lwr_ridge()) e.expert.lwr_ridge = x.lwr_ridge();
    if (x.has_monolithic()) e.expert.monolithic = x.monolithic();
  }
  if (p.has_regions()) {
    const auto& r = p.regions();
    if (r.has_split_threshold()) {
      e.regions.split_threshold = static_cast<std::size_t>(r.split_threshold());
    }
    if (r.has_min_child_size()) {
      e.regions.min_child_size = static_cast<std::size_t>(r.min_child_size());
    }
  }
  if (p.has_progress()) {
    const auto& g = p.progress();
    if (g.has_smoothing()) e.progress.smoothing = static_cast<std::size_t>(g.smoothing());
    if (g.has_window()) e.progress.window = static_cast<std::size_t>(g.window());
  }
  if (p.has_policy()) {
    const auto& y = p.policy();
    PolicyParams& q = e.policy;
    FromProto(y.kind(), q.kind);
    if (y.has_epsilon()) q.epsilon = y.epsilon();
    if (y.has_candidates()) q.candidates = static_cast<std::size_t>(y.candidates());
    if (y.has_absolute_progress()) q.absolute_progress = y.absolute_progress();
    if (y.has_progress_weight()) q.progress_weight = y.progress_weight();
    // A repeated field has no presence: an empty list keeps the default
    // (which is empty too).
    if (y.sensor_weights_size() > 0) {
      q.sensor_weights.assign(y.sensor_weights().begin(), y.sensor_weights().end());
    }
    if (y.has_global_memory()) {
      q.global_memory = static_cast<std::size_t>(y.global_memory());
    }
    FromProto(y.selection(), q.selection);
    if (y.has_temperature()) q.temperature = y.temperature();
    if (y.has_stale_halflife()) {
      q.stale_halflife = static_cast<std::size_t>(y.stale_halflife());
    }
  }
  if (p.has_steps()) e.steps = p.steps();
  if (p.has_seed()) e.seed = p.seed();
  if (p.has_runs()) e.runs = p.runs();
  if (p.has_output()) e.output = p.output();
  if (p.has_run_id()) e.run_id = p.run_id();
  return e;
}

void Validate(const Experiment& e) {
  if (e.world != "toy_room" && e.world != "playground") {
    Fail("world", "unknown world \"" + e.world + "\" (expected toy_room or playground)");
  }
  // Also refuses enum values outside the schema (a C++ caller's cast).
  CheckFinite(ToProto(e), "");

  if (e.steps == 0) Fail("steps", "must be at least 1");
  if (e.runs < 1 || e.runs > kMaxRuns) {
    Fail("runs", "must be in [1, " + std::to_string(kMaxRuns) + "], got " + std::to_string(e.runs));
  }
  if (e.output.empty()) Fail("output", "must not be empty");

  if (e.expert.k < 1) Fail("expert.k", "must be at least 1");
  if (e.expert.lwr_ridge < 0.0) Fail("expert.lwr_ridge", "must be >= 0");

  const std::size_t t = e.regions.split_threshold;
  if (t < 2) {
    Fail("regions.split_threshold", "must be at least 2, got " + std::to_string(t));
  }
  if (e.regions.min_child_size < 1) Fail("regions.min_child_size", "must be at least 1");
  // A region splits at T + 1 exemplars, and each side keeps min_child_size:
  // 2 * min_child_size <= T + 1, written so that it cannot overflow.
  if (e.regions.min_child_size > t / 2 + t % 2) {
    Fail("regions.min_child_size",
         "must be at most (split_threshold + 1) / 2 = " + std::to_string(t / 2 + t % 2) + ", got " +
             std::to_string(e.regions.min_child_size));
  }

  if (e.progress.smoothing > kMaxSmoothing) {
    Fail("progress.smoothing", "must be at most " + std::to_string(kMaxSmoothing) + ", got " +
                                   std::to_string(e.progress.smoothing));
  }
  if (e.progress.window < 1 || e.progress.window > kMaxWindow) {
    Fail("progress.window", "must be in [1, " + std::to_string(kMaxWindow) + "], got " +
                                std::to_string(e.progress.window));
  }

  const PolicyParams& p = e.policy;
  if (!(p.epsilon >= 0.0 && p.epsilon <= 1.0)) {
    Fail("policy.epsilon", "must be in [0, 1], got " + Fmt(p.epsilon));
  }
  if (p.candidates < 1 || p.candidates > kMaxCandidates) {
    Fail("policy.candidates", "must be in [1, " + std::to_string(kMaxCandidates) + "], got " +
                                  std::to_string(p.candidates));
  }
  if (p.global_memory < 1) Fail("policy.global_memory", "must be at least 1");
  if (!(p.temperature > 0.0)) {
    Fail("policy.temperature", "must be > 0, got " + Fmt(p.temperature));
  }
  if (p.stale_halflife > kMaxStaleHalflife) {
    Fail("policy.stale_halflife", "must be at most " + std::to_string(kMaxStaleHalflife) +
                                      ", got " + std::to_string(p.stale_halflife));
  }

  // Both worlds' parameters are checked, whichever world runs.
  const auto toy = Construct<ToyRoom>(e.toy_room, "toy_room", *config::ToyRoom::descriptor());
  const auto playground =
      Construct<Playground>(e.playground, "playground", *config::Playground::descriptor());
  const World& world = e.world == "toy_room" ? *toy : *playground;
  const std::size_t sensors = world.spec().sensor_dim();
  if (!p.sensor_weights.empty() && p.sensor_weights.size() != sensors) {
    Fail("policy.sensor_weights", "must be empty or hold one weight per sensor of " + e.world +
                                      " (" + std::to_string(sensors) + "), got " +
                                      std::to_string(p.sensor_weights.size()));
  }
}

Experiment ParseExperimentJson(std::string_view json) {
  ParseStrict(json, "");  // duplicate keys and syntax, with nlohmann's positions
  config::ExperimentConfig proto;
  pb::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status =
      pb::util::JsonStringToMessage(pb::StringPiece(json.data(), json.size()), &proto, options);
  if (!status.ok()) FailFromStatus(std::string(status.message()));
  Experiment e = FromProto(proto);
  Validate(e);
  return e;
}

Experiment LoadExperiment(const std::optional<std::filesystem::path>& file,
                          const std::vector<std::string>& overrides) {
  Json root = Json::object();
  if (file) {
    const std::string source = "config file \"" + file->string() + "\"";
    root = ParseStrict(ReadFile(*file), source);
    if (!root.is_object()) Fail("", source + ": must hold a JSON object");
  }
  for (const std::string& o : overrides) ApplyOverride(root, o);
  std::string text;
  try {
    text = root.dump();
  } catch (const Json::exception& e) {
    Fail("", std::string("invalid text in the config or an override: ") + e.what());
  }
  return ParseExperimentJson(text);
}

std::string ToJson(const Experiment& e) {
  pb::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string printed;
  const auto status = pb::util::MessageToJsonString(ToProto(e), &printed, options);
  if (!status.ok()) Fail("", "cannot print the config: " + std::string(status.message()));
  return Normalise(*config::ExperimentConfig::descriptor(), Json::parse(printed)).dump(2) + "\n";
}

std::unique_ptr<World> MakeWorld(const Experiment& e) {
  if (e.world == "toy_room") {
    return Construct<ToyRoom>(e.toy_room, "toy_room", *config::ToyRoom::descriptor());
  }
  if (e.world == "playground") {
    return Construct<Playground>(e.playground, "playground", *config::Playground::descriptor());
  }
  Fail("world", "unknown world \"" + e.world + "\" (expected toy_room or playground)");
}

}  // namespace iac
