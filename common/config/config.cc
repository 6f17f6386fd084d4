#include "common/config/config.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <utility>

#include "common/config/experiment.pb.h"
#include "common/iac/policy.h"

namespace iac {
namespace {

namespace pb = google::protobuf;
using Json = nlohmann::ordered_json;

// The range of Experiment::runs (docs/configuration.md).
constexpr std::uint32_t kMaxRuns = 1024;

[[noreturn]] void Fail(const std::string& field, const std::string& reason) {
  throw ConfigError(field, reason);
}

std::string Join(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

bool Known(WorldKind w) {
  return w == WorldKind::kToyRoom || w == WorldKind::kPlayground || w == WorldKind::kDoorRoom;
}

std::string UnknownValue(WorldKind w) {
  return "unknown value " + std::to_string(static_cast<int>(w));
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
    case PolicyKind::kQLearning:
      return config::Policy::Q_LEARNING;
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
    case config::Policy::Q_LEARNING:
      out = PolicyKind::kQLearning;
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

// "unknown value "<got>" (expected one of A, B, C)" for protobuf's reason
// `reason` about enum `type`, <got> being the first quoted text in it.
std::string UnknownEnumValue(const pb::EnumDescriptor& type, const std::string& reason) {
  std::string values;
  for (int i = 1; i < type.value_count(); ++i) {
    values += (i > 1 ? ", " : "") + type.value(i)->name();
  }
  const auto quoted = reason.find('"');
  const auto end = quoted == std::string::npos ? quoted : reason.find('"', quoted + 1);
  const std::string got = end == std::string::npos ? std::string("this value")
                                                   : reason.substr(quoted, end - quoted + 1);
  return "unknown value " + got + " (expected one of " + values + ")";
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
    reason = UnknownEnumValue(*f->enum_type(), reason);
  }
  Fail(path, reason);
}

// Follows nlohmann's parse events to know the JSON path of the value being
// parsed and the keys seen in each open object; fails on a key given twice.
class DuplicateKeyCheck {
 public:
  // `in` ("config file ...: " or empty) prefixes the reasons.
  explicit DuplicateKeyCheck(std::string in) : in_(std::move(in)) {}

  // nlohmann's parser callback; throws ConfigError "<path>: duplicate key".
  bool operator()(int /*depth*/, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        BeginElement();
        frames_.push_back({event == Json::parse_event_t::object_start, {}, {}, 0});
        break;
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        if (!frames_.empty()) frames_.pop_back();
        break;
      case Json::parse_event_t::key:
        OnKey(parsed.get<std::string>());
        break;
      case Json::parse_event_t::value:
        BeginElement();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool object;
    std::set<std::string> keys;
    std::string key;        // member being parsed (objects)
    std::size_t index = 0;  // elements begun so far (arrays)
  };

  void BeginElement() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
  }

  void OnKey(std::string key) {
    Frame& f = frames_.back();
    const bool fresh = f.keys.insert(key).second;
    f.key = std::move(key);
    if (!fresh) Fail(Path(), in_ + "duplicate key");
  }

  // "policy.sensor_weights[2]": the open objects' keys and arrays' indices.
  std::string Path() const {
    std::string p;
    for (const Frame& f : frames_) {
      p = f.object ? Join(p, f.key) : p + "[" + std::to_string(f.index - 1) + "]";
    }
    return p;
  }

  std::string in_;
  std::vector<Frame> frames_;
};

// Parses `text` with nlohmann::json, refusing duplicate keys (which protobuf
// accepts for some fields and nlohmann silently drops), naming their path.
// `source` ("config file ...") prefixes the reasons, if not empty.
Json ParseStrict(std::string_view text, const std::string& source) {
  const std::string in = source.empty() ? std::string() : source + ": ";
  DuplicateKeyCheck check(in);
  try {
    return Json::parse(text.begin(), text.end(), std::ref(check));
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

// ---------------------------------------------------------------------------
// The structs to the proto (Put: every field) and back (Take: the fields
// present; the others keep the structs' defaults).

void Put(const ToyRoomParams& q, config::ToyRoom& t) {
  t.set_unlearnable_share(q.unlearnable_share);
  t.set_max_distance(q.max_distance);
  t.set_step_length(q.step_length);
  t.set_turn_angle(q.turn_angle);
  t.set_sensor_noise(q.sensor_noise);
}

void Put(const PlaygroundParams& q, config::Playground& g) {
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

void Put(const DoorRoomParams& q, config::DoorRoom& d) {
  d.set_hall_share(q.hall_share);
  d.set_lever_lo(q.lever_lo);
  d.set_lever_hi(q.lever_hi);
  d.set_light_amplitude(q.light_amplitude);
  d.set_light_cycles(q.light_cycles);
}

void Put(const ExpertParams& q, config::Expert& x) {
  x.set_kind(ToProto(q.kind));
  x.set_k(q.k);
  x.set_lwr_ridge(q.lwr_ridge);
  x.set_monolithic(q.monolithic);
}

void Put(const PolicyParams& q, config::Policy& y) {
  y.set_kind(ToProto(q.kind));
  y.set_epsilon(q.epsilon);
  y.set_candidates(q.candidates);
  y.set_absolute_progress(q.absolute_progress);
  y.set_progress_weight(q.progress_weight);
  for (const double w : q.sensor_weights) y.add_sensor_weights(w);
  y.set_global_memory(q.global_memory);
  y.set_selection(ToProto(q.selection));
  y.set_temperature(q.temperature);
  y.set_stale_halflife(q.stale_halflife);
  y.set_discount(q.discount);
  y.set_learning_rate(q.learning_rate);
}

void Take(const config::ToyRoom& t, ToyRoomParams& q) {
  if (t.has_unlearnable_share()) q.unlearnable_share = t.unlearnable_share();
  if (t.has_max_distance()) q.max_distance = t.max_distance();
  if (t.has_step_length()) q.step_length = t.step_length();
  if (t.has_turn_angle()) q.turn_angle = t.turn_angle();
  if (t.has_sensor_noise()) q.sensor_noise = t.sensor_noise();
}

void Take(const config::Playground& g, PlaygroundParams& q) {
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
  if (g.has_spontaneous_oscillation()) q.spontaneous_oscillation = g.spontaneous_oscillation();
}

void Take(const config::DoorRoom& d, DoorRoomParams& q) {
  if (d.has_hall_share()) q.hall_share = d.hall_share();
  if (d.has_lever_lo()) q.lever_lo = d.lever_lo();
  if (d.has_lever_hi()) q.lever_hi = d.lever_hi();
  if (d.has_light_amplitude()) q.light_amplitude = d.light_amplitude();
  if (d.has_light_cycles()) q.light_cycles = d.light_cycles();
}

void Take(const config::Expert& x, ExpertParams& q) {
  FromProto(x.kind(), q.kind);
  if (x.has_k()) q.k = static_cast<std::size_t>(x.k());
  if (x.has_lwr_ridge()) q.lwr_ridge = x.lwr_ridge();
  if (x.has_monolithic()) q.monolithic = x.monolithic();
}

void Take(const config::Regions& r, RegionParams& q) {
  if (r.has_split_threshold()) q.split_threshold = static_cast<std::size_t>(r.split_threshold());
  if (r.has_min_child_size()) q.min_child_size = static_cast<std::size_t>(r.min_child_size());
  if (r.has_balanced_ties()) q.balanced_ties = r.balanced_ties();
}

void Take(const config::Progress& g, ProgressParams& q) {
  if (g.has_smoothing()) q.smoothing = static_cast<std::size_t>(g.smoothing());
  if (g.has_window()) q.window = static_cast<std::size_t>(g.window());
}

void Take(const config::Policy& y, PolicyParams& q) {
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
  if (y.has_global_memory()) q.global_memory = static_cast<std::size_t>(y.global_memory());
  FromProto(y.selection(), q.selection);
  if (y.has_temperature()) q.temperature = y.temperature();
  if (y.has_stale_halflife()) q.stale_halflife = static_cast<std::size_t>(y.stale_halflife());
  if (y.has_discount()) q.discount = y.discount();
  if (y.has_learning_rate()) q.learning_rate = y.learning_rate();
}

// ---------------------------------------------------------------------------
// Validation: each struct's own Invalid(), its fields prefixed with the
// struct's JSON name.

std::optional<ParamError> Within(const char* prefix, std::optional<ParamError> e) {
  if (e) e->field = std::string(prefix) + "." + e->field;
  return e;
}

// The top-level fields that belong to no struct.
std::optional<ParamError> InvalidRun(const Experiment& e) {
  if (!Known(e.world)) return ParamError{"world", UnknownValue(e.world)};
  if (e.steps == 0) return ParamError{"steps", "must be at least 1"};
  if (e.runs < 1 || e.runs > kMaxRuns) {
    return ParamError{
        "runs", "must be in [1, " + std::to_string(kMaxRuns) + "], got " + std::to_string(e.runs)};
  }
  if (e.output.empty()) return ParamError{"output", "must not be empty"};
  return std::nullopt;
}

}  // namespace

// ---------------------------------------------------------------------------

std::string_view ToString(WorldKind world) {
  switch (world) {
    case WorldKind::kToyRoom:
      return "toy_room";
    case WorldKind::kPlayground:
      return "playground";
    case WorldKind::kDoorRoom:
      return "door_room";
  }
  return "unknown";
}

WorldKind ParseWorldKind(std::string_view name) {
  if (name == ToString(WorldKind::kToyRoom)) return WorldKind::kToyRoom;
  if (name == ToString(WorldKind::kPlayground)) return WorldKind::kPlayground;
  if (name == ToString(WorldKind::kDoorRoom)) return WorldKind::kDoorRoom;
  Fail("world",
       "unknown world \"" + std::string(name) + "\" (expected toy_room, playground or door_room)");
}

config::ExperimentConfig ToProto(const Experiment& e) {
  if (!Known(e.world)) Fail("world", UnknownValue(e.world));
  config::ExperimentConfig p;
  p.set_world(std::string(ToString(e.world)));
  Put(e.toy_room, *p.mutable_toy_room());
  Put(e.playground, *p.mutable_playground());
  Put(e.door_room, *p.mutable_door_room());
  Put(e.expert, *p.mutable_expert());
  p.mutable_regions()->set_split_threshold(e.regions.split_threshold);
  p.mutable_regions()->set_min_child_size(e.regions.min_child_size);
  p.mutable_regions()->set_balanced_ties(e.regions.balanced_ties);
  p.mutable_progress()->set_smoothing(e.progress.smoothing);
  p.mutable_progress()->set_window(e.progress.window);
  Put(e.policy, *p.mutable_policy());
  p.set_steps(e.steps);
  p.set_seed(e.seed);
  p.set_runs(e.runs);
  p.set_output(e.output);
  p.set_run_id(e.run_id);
  return p;
}

Experiment FromProto(const config::ExperimentConfig& p) {
  Experiment e;
  if (p.has_world()) e.world = ParseWorldKind(p.world());
  if (p.has_toy_room()) Take(p.toy_room(), e.toy_room);
  if (p.has_playground()) Take(p.playground(), e.playground);
  if (p.has_door_room()) Take(p.door_room(), e.door_room);
  if (p.has_expert()) Take(p.expert(), e.expert);
  if (p.has_regions()) Take(p.regions(), e.regions);
  if (p.has_progress()) Take(p.progress(), e.progress);
  if (p.has_policy()) Take(p.policy(), e.policy);
  if (p.has_steps()) e.steps = p.steps();
  if (p.has_seed()) e.seed = p.seed();
  if (p.has_runs()) e.runs = p.runs();
  if (p.has_output()) e.output = p.output();
  if (p.has_run_id()) e.run_id = p.run_id();
  return e;
}

std::optional<ParamError> Invalid(const Experiment& e) {
  if (auto err = InvalidRun(e)) return err;
  if (auto err = Within("expert", Invalid(e.expert))) return err;
  if (auto err = Within("regions", Invalid(e.regions))) return err;
  if (auto err = Within("progress", Invalid(e.progress))) return err;
  if (auto err = Within("policy", Invalid(e.policy))) return err;
  // Both worlds' parameters, whichever world runs.
  if (auto err = Within("toy_room", Invalid(e.toy_room))) return err;
  if (auto err = Within("playground", Invalid(e.playground))) return err;
  if (auto err = Within("door_room", Invalid(e.door_room))) return err;
  return Within("policy", InvalidFor(e.policy, MakeWorld(e)->spec()));
}

void Validate(const Experiment& e) {
  if (const auto err = Invalid(e)) Fail(err->field, err->reason);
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
  switch (e.world) {
    case WorldKind::kToyRoom:
      if (const auto err = Within("toy_room", Invalid(e.toy_room))) Fail(err->field, err->reason);
      return std::make_unique<ToyRoom>(e.toy_room);
    case WorldKind::kPlayground:
      if (const auto err = Within("playground", Invalid(e.playground))) {
        Fail(err->field, err->reason);
      }
      return std::make_unique<Playground>(e.playground);
    case WorldKind::kDoorRoom:
      if (const auto err = Within("door_room", Invalid(e.door_room))) {
        Fail(err->field, err->reason);
      }
      return std::make_unique<DoorRoom>(e.door_room);
  }
  Fail("world", UnknownValue(e.world));
}

}  // namespace iac
