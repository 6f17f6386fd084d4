// The experiment configuration: one JSON document
// whose schema is the protobuf message iac.config.ExperimentConfig
// (common/config/experiment.proto), read with JsonStringToMessage and checked
// here, so that the runner and every service refuse the same bad configs with
// the same message naming the bad field. docs/configuration.md lists the
// fields, their defaults and their ranges.
//
// The defaults live in the plain structs only (common/iac/params.h and the
// worlds' headers); a field absent from the JSON keeps the struct's default.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "common/iac/params.h"
#include "common/worlds/door_room.h"
#include "common/worlds/playground.h"
#include "common/worlds/toy_room.h"
#include "common/worlds/world.h"

namespace iac {

namespace config {
class ExperimentConfig;  // generated from experiment.proto
}  // namespace config

// Field-by-field equality of the parameter structs, which declare none. Each
// destructures its struct, so adding a field to a struct breaks the build
// here: then add it to experiment.proto, config.cc and docs/configuration.md.
inline bool operator==(const ExpertParams& a, const ExpertParams& b) {
  const auto& [k1, n1, r1, m1] = a;
  const auto& [k2, n2, r2, m2] = b;
  return std::tie(k1, n1, r1, m1) == std::tie(k2, n2, r2, m2);
}
inline bool operator==(const RegionParams& a, const RegionParams& b) {
  const auto& [t1, m1, b1] = a;
  const auto& [t2, m2, b2] = b;
  return std::tie(t1, m1, b1) == std::tie(t2, m2, b2);
}
inline bool operator==(const ProgressParams& a, const ProgressParams& b) {
  const auto& [s1, w1] = a;
  const auto& [s2, w2] = b;
  return std::tie(s1, w1) == std::tie(s2, w2);
}
inline bool operator==(const PolicyParams& a, const PolicyParams& b) {
  const auto& [k1, e1, c1, ab1, pw1, sw1, gm1, sl1, t1, h1, d1, l1] = a;
  const auto& [k2, e2, c2, ab2, pw2, sw2, gm2, sl2, t2, h2, d2, l2] = b;
  return std::tie(k1, e1, c1, ab1, pw1, sw1, gm1, sl1, t1, h1, d1, l1) ==
         std::tie(k2, e2, c2, ab2, pw2, sw2, gm2, sl2, t2, h2, d2, l2);
}
inline bool operator==(const ToyRoomParams& a, const ToyRoomParams& b) {
  const auto& [u1, m1, s1, t1, n1] = a;
  const auto& [u2, m2, s2, t2, n2] = b;
  return std::tie(u1, m1, s1, t1, n1) == std::tie(u2, m2, s2, t2, n2);
}
inline bool operator==(const PlaygroundParams& a, const PlaygroundParams& b) {
  const auto& [a1, b1, c1, d1, e1, f1, g1, h1, i1, j1, k1] = a;
  const auto& [a2, b2, c2, d2, e2, f2, g2, h2, i2, j2, k2] = b;
  return std::tie(a1, b1, c1, d1, e1, f1, g1, h1, i1, j1, k1) ==
         std::tie(a2, b2, c2, d2, e2, f2, g2, h2, i2, j2, k2);
}

inline bool operator==(const DoorRoomParams& a, const DoorRoomParams& b) {
  const auto& [h1, l1, u1, a1, c1] = a;
  const auto& [h2, l2, u2, a2, c2] = b;
  return std::tie(h1, l1, u1, a1, c1) == std::tie(h2, l2, u2, a2, c2);
}

// The simulated worlds a config can name.
enum class WorldKind {
  kToyRoom,     // "toy_room": paper §6 (common/worlds/toy_room.h)
  kPlayground,  // "playground": paper §7 (common/worlds/playground.h)
  kDoorRoom,    // "door_room": a world with memory (common/worlds/door_room.h)
};

// The world's name in the JSON config and in its WorldSpec: "toy_room",
// "playground" or "door_room" ("unknown" for a value outside the enum).
std::string_view ToString(WorldKind world);
// The world named `name`; throws ConfigError on "world" for any other name:
// unknown world "<name>" (expected toy_room, playground or door_room).
WorldKind ParseWorldKind(std::string_view name);

// Everything one experiment needs: the world, the learner's parameters, and
// how long, how often and where to run it.
struct Experiment {
  WorldKind world = WorldKind::kToyRoom;
  ToyRoomParams toy_room;
  PlaygroundParams playground;
  DoorRoomParams door_room;
  ExpertParams expert;
  RegionParams regions;
  ProgressParams progress;
  PolicyParams policy;
  std::uint64_t steps = 5000;  // actions per run
  std::uint64_t seed = 1;      // seed of the first run (iac-run: run i has seed + i)
  std::uint32_t runs = 1;      // independent runs
  std::string output = "out";  // directory for the run's files
  std::string run_id;          // carried by every sample; empty: chosen by the runner

  bool operator==(const Experiment&) const = default;
};

// A configuration that cannot be used. what() is "<field>: <reason>", the
// field named by its JSON path (for example "progress.smoothing: must be at
// most 100000"); field() is that path alone, empty when the error is not about
// one field (an unreadable file, malformed JSON).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& field, const std::string& reason)
      : std::runtime_error(field.empty() ? reason : field + ": " + reason), field_(field) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

// Parses a JSON experiment config (snake_case field names as in the proto,
// enums as strings, e.g. {"policy":{"kind":"IAC","epsilon":0.35}}), then
// Validate()s it. Throws ConfigError naming the field on an unknown field, an
// ill-typed or out-of-range value, or a duplicate key.
Experiment ParseExperimentJson(std::string_view json);

// Reads `file` (or starts from {} without one), applies each override
// "a.b.c=value" in order, then parses as ParseExperimentJson does. The value of
// an override is taken as JSON if it parses as JSON (numbers, true/false,
// arrays, quoted strings), otherwise as a string; a value for a string field
// (world, output, run_id) is always taken as that string unless quoted. Throws
// ConfigError naming the file if it cannot be read or is not JSON, and naming
// the override if it is malformed or its path goes through a non-object.
Experiment LoadExperiment(const std::optional<std::filesystem::path>& file,
                          const std::vector<std::string>& overrides);

// The first field of `e` out of range, named by its JSON path
// ("progress.smoothing"), or nothing; the ranges are in
// docs/configuration.md. In order: world, steps, runs, output, then each
// struct's own Invalid() (expert, regions, progress, policy, toy_room and
// playground and door_room, every world whichever one runs), then whether
// policy.sensor_weights fits the configured world.
std::optional<ParamError> Invalid(const Experiment& e);

// Throws ConfigError with Invalid(e)'s field and reason, if any.
void Validate(const Experiment& e);

// The full resolved config (every field, defaults included) as pretty JSON
// with the proto's field names; ParseExperimentJson(ToJson(e)) == e. 64-bit
// integers are written as JSON numbers, not as proto3's quoted strings (both
// are accepted on input).
std::string ToJson(const Experiment& e);

// The proto of `e` with every field set, and back. FromProto applies only the
// fields present (the others keep the structs' defaults) and throws
// ConfigError on an enum value outside the schema or an unknown world name;
// it does not Validate(). ToProto throws ConfigError on an enum value (world
// included) outside the C++ enums.
config::ExperimentConfig ToProto(const Experiment& e);
Experiment FromProto(const config::ExperimentConfig& proto);

// A fresh world of the configured kind with its parameters (not yet Reset).
// Throws ConfigError if `e.world` is outside the enum or the world's
// parameters are out of range (Invalid, on "toy_room.<field>" or
// "playground.<field>", "door_room.<field>").
std::unique_ptr<World> MakeWorld(const Experiment& e);

}  // namespace iac
