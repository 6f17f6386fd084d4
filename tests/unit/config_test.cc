// The experiment configuration: JSON through the proto schema into the plain
// structs, the validation ranges, the --set overrides, and the resolved JSON.
#include "common/config/config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

namespace iac {
namespace {

using ::testing::HasSubstr;

// Parses `json`, expects a ConfigError on `field`, and returns its what().
std::string RefusedOn(const std::string& json, const std::string& field) {
  try {
    ParseExperimentJson(json);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), field) << json << " -> " << e.what();
    EXPECT_THAT(e.what(), HasSubstr(field)) << json;
    return e.what();
  }
  ADD_FAILURE() << json << " was accepted; expected a ConfigError on " << field;
  return "";
}

std::string ErrorOf(const std::optional<std::filesystem::path>& file,
                    const std::vector<std::string>& overrides) {
  try {
    LoadExperiment(file, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted; expected a ConfigError";
  return "";
}

std::filesystem::path WriteTemp(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::path(::testing::TempDir()) / name;
  std::ofstream(path) << text;
  return path;
}

// An Experiment with every field away from its default.
Experiment NonDefault() {
  Experiment e;
  e.world = WorldKind::kPlayground;
  e.toy_room = {0.25, 2.0, 0.125, 1.0, 0.03};
  e.playground = {0.2, 0.35, 0.8, 0.25, 0.1, 0.5, 0.1, 0.45, 0.2, 0.6, 0.05};
  e.expert = {ExpertKind::kLwr, 7, 1e-3, true};
  e.regions = {100, 3, true};
  e.door_room = {0.4, 0.1, 0.3, 0.25, 2.0};
  e.progress = {10, 20};
  e.policy.kind = PolicyKind::kGlobalProgress;
  e.policy.epsilon = 0.15;
  e.policy.candidates = 32;
  e.policy.absolute_progress = true;
  e.policy.progress_weight = 0.5;
  e.policy.sensor_weights = {0.0, 1.0 / 3.0, -2.5};
  e.policy.global_memory = 99;
  e.policy.selection = SelectionRule::kSoftmax;
  e.policy.temperature = 0.05;
  e.policy.stale_halflife = 500;
  e.policy.discount = 0.5;
  e.policy.learning_rate = 0.25;
  e.steps = 15000;
  e.seed = std::numeric_limits<std::uint64_t>::max();
  e.runs = 100;
  e.output = "results/iac";
  e.run_id = "run-7";
  return e;
}

// Tests that {} and no file at all give every struct's own defaults.
TEST(ConfigTest, EmptyObjectGivesTheStructDefaults) {
  const Experiment e = ParseExperimentJson("{}");
  EXPECT_EQ(e, Experiment{});
  EXPECT_EQ(e.world, WorldKind::kToyRoom);
  EXPECT_EQ(e.toy_room, ToyRoomParams{});
  EXPECT_EQ(e.playground, PlaygroundParams{});
  EXPECT_EQ(e.expert, ExpertParams{});
  EXPECT_EQ(e.regions, RegionParams{});
  EXPECT_EQ(e.progress, ProgressParams{});
  EXPECT_EQ(e.policy, PolicyParams{});
  EXPECT_EQ(e.steps, 5000u);
  EXPECT_EQ(e.seed, 1u);
  EXPECT_EQ(e.runs, 1u);
  EXPECT_EQ(e.output, "out");
  EXPECT_EQ(e.run_id, "");
  EXPECT_EQ(LoadExperiment(std::nullopt, {}), Experiment{});
}

// Tests that the fields given are set and every other one keeps its default.
TEST(ConfigTest, PartialJsonSetsOnlyItsFields) {
  const Experiment e = ParseExperimentJson(
      R"({"world":"toy_room","policy":{"kind":"MAX","epsilon":0.15},)"
      R"("progress":{"smoothing":30,"window":10},"expert":{"kind":"KNN","k":3}})");
  Experiment want;
  want.policy.kind = PolicyKind::kMax;
  want.policy.epsilon = 0.15;
  want.progress.smoothing = 30;
  want.progress.window = 10;
  want.expert.kind = ExpertKind::kKnn;
  want.expert.k = 3;
  EXPECT_EQ(e, want);
  // The "unspecified" enum value and null both mean the default.
  EXPECT_EQ(ParseExperimentJson(R"({"policy":{"kind":"KIND_UNSPECIFIED","epsilon":null}})"),
            Experiment{});
  // proto3 JSON also accepts 64-bit integers as strings.
  EXPECT_EQ(ParseExperimentJson(R"({"steps":"1234"})").steps, 1234u);
}

// Tests that ToJson of a config with every field changed parses back equal,
// and that the defaults round-trip too.
TEST(ConfigTest, ToJsonRoundTripsEveryField) {
  const Experiment e = NonDefault();
  EXPECT_EQ(ParseExperimentJson(ToJson(e)), e);
  EXPECT_EQ(ParseExperimentJson(ToJson(Experiment{})), Experiment{});
  EXPECT_EQ(ToJson(ParseExperimentJson(ToJson(e))), ToJson(e));
}

// Tests that the resolved JSON holds every field, defaults included, with
// enums as names and 64-bit integers as numbers.
TEST(ConfigTest, ToJsonPrintsEveryFieldWithDefaults) {
  const auto j = nlohmann::json::parse(ToJson(Experiment{}));
  EXPECT_EQ(j.size(), 13u);
  EXPECT_EQ(j.at("world"), "toy_room");
  EXPECT_EQ(j.at("steps"), 5000);
  EXPECT_TRUE(j.at("steps").is_number_unsigned());
  EXPECT_EQ(j.at("seed"), 1);
  EXPECT_EQ(j.at("runs"), 1);
  EXPECT_EQ(j.at("output"), "out");
  EXPECT_EQ(j.at("run_id"), "");
  EXPECT_EQ(j.at("toy_room").size(), 5u);
  EXPECT_DOUBLE_EQ(j.at("toy_room").at("unlearnable_share").get<double>(), 1.0 / 3.0);
  EXPECT_EQ(j.at("playground").size(), 11u);
  EXPECT_EQ(j.at("door_room").size(), 5u);
  EXPECT_EQ(j.at("door_room").at("lever_lo"), 0.7);
  EXPECT_EQ(j.at("regions").at("balanced_ties"), false);
  EXPECT_EQ(j.at("expert").at("kind"), "NEAREST_NEIGHBOUR");
  EXPECT_EQ(j.at("expert").at("k"), 5);
  EXPECT_EQ(j.at("expert").at("monolithic"), false);
  EXPECT_EQ(j.at("regions").at("split_threshold"), 250);
  EXPECT_EQ(j.at("regions").at("min_child_size"), 1);
  EXPECT_EQ(j.at("progress").at("smoothing"), 25);
  EXPECT_EQ(j.at("progress").at("window"), 15);
  EXPECT_EQ(j.at("policy").at("kind"), "IAC");
  EXPECT_EQ(j.at("policy").at("epsilon"), 0.35);
  EXPECT_EQ(j.at("policy").at("candidates"), 100);
  EXPECT_EQ(j.at("policy").at("sensor_weights"), nlohmann::json::array());
  EXPECT_EQ(j.at("policy").at("global_memory"), 250);
  EXPECT_EQ(j.at("policy").at("selection"), "ARGMAX");
  EXPECT_EQ(j.at("policy").at("temperature"), 0.01);
  EXPECT_EQ(j.at("policy").at("stale_halflife"), 0);
  EXPECT_EQ(j.at("policy").at("discount"), 0.9);
  EXPECT_EQ(j.at("policy").at("learning_rate"), 0.1);
  EXPECT_EQ(j.at("policy").size(), 12u);
  // The largest seed survives as an exact number.
  EXPECT_EQ(nlohmann::json::parse(ToJson(NonDefault())).at("seed").get<std::uint64_t>(),
            std::numeric_limits<std::uint64_t>::max());
}

// Tests that an unknown field, at the top level or nested, is named.
TEST(ConfigTest, RefusesUnknownFields) {
  EXPECT_THAT(RefusedOn(R"({"stepz":10})", "stepz"), HasSubstr("unknown field"));
  EXPECT_THAT(RefusedOn(R"({"policy":{"foo":1}})", "policy.foo"), HasSubstr("unknown field"));
  RefusedOn(R"({"toy_room":{"max_distance":1,"radius":2}})", "toy_room.radius");
  // camelCase names are not the schema's (only snake_case is documented),
  // but protobuf accepts them as aliases; they still land on the right field.
  EXPECT_EQ(ParseExperimentJson(R"({"regions":{"splitThreshold":40}})").regions.split_threshold,
            40u);
}

// Tests that a value of the wrong JSON type is refused and named.
TEST(ConfigTest, RefusesIllTypedValues) {
  EXPECT_THAT(RefusedOn(R"({"steps":"many"})", "steps"), HasSubstr("many"));
  EXPECT_THAT(RefusedOn(R"({"policy":{"epsilon":"x"}})", "policy.epsilon"), HasSubstr("\"x\""));
  RefusedOn(R"({"steps":-1})", "steps");
  RefusedOn(R"({"steps":1.5})", "steps");
  RefusedOn(R"({"runs":5000000000})", "runs");
  RefusedOn(R"({"world":5})", "world");
  RefusedOn(R"({"policy":5})", "policy");
  RefusedOn(R"({"policy":{"candidates":true}})", "policy.candidates");
  RefusedOn(R"({"policy":{"sensor_weights":[1,"a"]}})", "policy.sensor_weights[1]");
  RefusedOn(R"({"policy":{"epsilon":[0.1]}})", "policy.epsilon");
  EXPECT_THAT(RefusedOn(R"({"policy":{"epsilon":{}}})", "policy.epsilon"),
              HasSubstr("got an object"));
  RefusedOn(R"({"steps":{"a":1}})", "steps");
  RefusedOn(R"({"policy":{"sensor_weights":[{}]}})", "policy.sensor_weights");
}

// Tests that an enum name or number outside the schema is named, and that
// the message lists the accepted names.
TEST(ConfigTest, RefusesUnknownEnumValues) {
  const std::string what = RefusedOn(R"({"policy":{"kind":"CURIOUS"}})", "policy.kind");
  EXPECT_THAT(what, HasSubstr("CURIOUS"));
  EXPECT_THAT(what, HasSubstr("IAC, MAX, RANDOM, GLOBAL_PROGRESS"));
  RefusedOn(R"({"expert":{"kind":"knn"}})", "expert.kind");  // names are case-sensitive
  RefusedOn(R"({"expert":{"kind":7}})", "expert.kind");
  EXPECT_EQ(ParseExperimentJson(R"({"expert":{"kind":2}})").expert.kind, ExpertKind::kKnn);
}

// Tests that each range of docs/configuration.md holds at and just past its
// bounds.
TEST(ConfigTest, RefusesOutOfRangeValues) {
  RefusedOn(R"({"world":"mars"})", "world");
  RefusedOn(R"({"steps":0})", "steps");
  RefusedOn(R"({"runs":0})", "runs");
  RefusedOn(R"({"runs":1025})", "runs");
  EXPECT_EQ(ParseExperimentJson(R"({"runs":1024})").runs, 1024u);
  RefusedOn(R"({"output":""})", "output");
  EXPECT_THAT(RefusedOn(R"({"policy":{"epsilon":1.5}})", "policy.epsilon"), HasSubstr("[0, 1]"));
  RefusedOn(R"({"policy":{"epsilon":-0.01}})", "policy.epsilon");
  EXPECT_EQ(ParseExperimentJson(R"({"policy":{"epsilon":1}})").policy.epsilon, 1.0);
  EXPECT_EQ(ParseExperimentJson(R"({"policy":{"epsilon":0}})").policy.epsilon, 0.0);
  RefusedOn(R"({"policy":{"candidates":0}})", "policy.candidates");
  RefusedOn(R"({"policy":{"candidates":1000001}})", "policy.candidates");
  RefusedOn(R"({"policy":{"global_memory":0}})", "policy.global_memory");
  RefusedOn(R"({"policy":{"temperature":0}})", "policy.temperature");
  RefusedOn(R"({"policy":{"temperature":-1}})", "policy.temperature");
  RefusedOn(R"({"policy":{"stale_halflife":100000001}})", "policy.stale_halflife");
  EXPECT_THAT(RefusedOn(R"({"policy":{"selection":"GREEDY"}})", "policy.selection"),
              HasSubstr("ARGMAX, PROPORTIONAL, SOFTMAX"));
  EXPECT_EQ(ParseExperimentJson(R"({"policy":{"selection":"PROPORTIONAL"}})").policy.selection,
            SelectionRule::kProportional);
  RefusedOn(R"({"progress":{"smoothing":100001}})", "progress.smoothing");
  RefusedOn(R"({"progress":{"smoothing":18446744073709551615}})", "progress.smoothing");
  EXPECT_EQ(ParseExperimentJson(R"({"progress":{"smoothing":0}})").progress.smoothing, 0u);
  RefusedOn(R"({"progress":{"window":0}})", "progress.window");
  RefusedOn(R"({"progress":{"window":100001}})", "progress.window");
  RefusedOn(R"({"regions":{"split_threshold":1}})", "regions.split_threshold");
  RefusedOn(R"({"regions":{"min_child_size":0}})", "regions.min_child_size");
  // T = 250: a splitting region holds 251, so each side can keep up to 125.
  EXPECT_EQ(ParseExperimentJson(R"({"regions":{"min_child_size":125}})").regions.min_child_size,
            125u);
  RefusedOn(R"({"regions":{"min_child_size":126}})", "regions.min_child_size");
  // T = 2 (the smallest): 3 exemplars, one on each side at least.
  RefusedOn(R"({"regions":{"split_threshold":2,"min_child_size":2}})", "regions.min_child_size");
  RefusedOn(R"({"regions":{"split_threshold":18446744073709551615,)"
            R"("min_child_size":18446744073709551615}})",
            "regions.min_child_size");
  RefusedOn(R"({"expert":{"k":0}})", "expert.k");
  RefusedOn(R"({"expert":{"lwr_ridge":-1e-9}})", "expert.lwr_ridge");
  // proto3 JSON spells non-finite doubles as strings.
  EXPECT_THAT(RefusedOn(R"({"policy":{"epsilon":"NaN"}})", "policy.epsilon"), HasSubstr("finite"));
  RefusedOn(R"({"expert":{"lwr_ridge":"Infinity"}})", "expert.lwr_ridge");
  RefusedOn(R"({"policy":{"progress_weight":"-Infinity"}})", "policy.progress_weight");
  RefusedOn(R"({"policy":{"sensor_weights":[0,"NaN"]}})", "policy.sensor_weights[1]");
}

// Tests that sensor_weights must be empty or hold one weight per sensor of
// the configured world: 1 for the toy room, 3 for the playground.
TEST(ConfigTest, SensorWeightsMatchTheWorld) {
  EXPECT_THAT(RefusedOn(R"({"policy":{"sensor_weights":[1,2]}})", "policy.sensor_weights"),
              HasSubstr("(1), got 2"));
  EXPECT_EQ(ParseExperimentJson(R"({"policy":{"sensor_weights":[0.5]}})").policy.sensor_weights,
            std::vector<double>{0.5});
  EXPECT_THAT(RefusedOn(R"({"world":"playground","policy":{"sensor_weights":[1]}})",
                        "policy.sensor_weights"),
              HasSubstr("(3), got 1"));
  EXPECT_EQ(ParseExperimentJson(R"({"world":"playground","policy":{"sensor_weights":[0,1,0]}})")
                .policy.sensor_weights,
            (std::vector<double>{0, 1, 0}));
}

// Tests that the worlds' own checks come back as ConfigErrors on the
// prefixed field, for both worlds whichever one runs.
TEST(ConfigTest, RefusesBadWorldParameters) {
  EXPECT_THAT(RefusedOn(R"({"toy_room":{"unlearnable_share":1.2}})", "toy_room.unlearnable_share"),
              HasSubstr("1.2"));
  RefusedOn(R"({"toy_room":{"max_distance":0}})", "toy_room.max_distance");
  RefusedOn(R"({"toy_room":{"sensor_noise":-0.1}})", "toy_room.sensor_noise");
  RefusedOn(R"({"world":"toy_room","playground":{"gaze_radius":0}})", "playground.gaze_radius");
  RefusedOn(R"({"world":"playground","playground":{"bite_depth":1.5}})", "playground.bite_depth");
}

// Tests that a key given twice is named rather than silently resolved, and
// that malformed JSON or a non-object is refused.
TEST(ConfigTest, RefusesDuplicateKeysAndMalformedJson) {
  EXPECT_THAT(RefusedOn(R"({"steps":5,"steps":6})", "steps"), HasSubstr("duplicate"));
  RefusedOn(R"({"policy":{"epsilon":0.1,"epsilon":0.2}})", "policy.epsilon");
  RefusedOn(R"({"policy":{},"policy":{}})", "policy");
  EXPECT_THAT(RefusedOn(R"({"steps":)", ""), HasSubstr("invalid JSON"));
  RefusedOn("[1]", "");
  RefusedOn("", "");
}

// Tests that Validate names the bad field of structs filled in C++.
TEST(ConfigTest, ValidateNamesBadStructFields) {
  Experiment e;
  EXPECT_NO_THROW(Validate(e));
  e.policy.epsilon = std::nan("");
  EXPECT_THROW(Validate(e), ConfigError);
  try {
    Validate(e);
  } catch (const ConfigError& err) {
    EXPECT_EQ(err.field(), "policy.epsilon");
  }
  e = Experiment{};
  e.expert.kind = static_cast<ExpertKind>(42);
  try {
    Validate(e);
    ADD_FAILURE() << "an out-of-range enum was accepted";
  } catch (const ConfigError& err) {
    EXPECT_EQ(err.field(), "expert.kind");
  }
  EXPECT_NO_THROW(Validate(NonDefault()));
}

// Tests that overrides apply onto the defaults without a file.
TEST(ConfigTest, OverridesApplyOntoDefaults) {
  const Experiment e =
      LoadExperiment(std::nullopt, {"policy.epsilon=0.1", "world=playground", "expert.kind=KNN"});
  Experiment want;
  want.policy.epsilon = 0.1;
  want.world = WorldKind::kPlayground;
  want.expert.kind = ExpertKind::kKnn;
  EXPECT_EQ(e, want);
}

// Tests that overrides replace the file's values, leave its other values,
// apply in order, and take JSON values (arrays, booleans, quoted strings).
TEST(ConfigTest, OverridesApplyOntoTheFile) {
  const auto file = WriteTemp("config_test_base.json",
                              R"({"policy":{"epsilon":0.2,"candidates":50},"steps":300})");
  const Experiment e = LoadExperiment(
      file, {"policy.epsilon=0.05", "steps=10", "steps=20", "world=playground",
             "policy.sensor_weights=[0, 1, 0.5]", "expert.monolithic=true", "run_id=42",
             "output=\"quoted dir\"", "regions.split_threshold=\"64\""});
  EXPECT_EQ(e.policy.epsilon, 0.05);
  EXPECT_EQ(e.policy.candidates, 50u);
  EXPECT_EQ(e.steps, 20u);
  EXPECT_EQ(e.world, WorldKind::kPlayground);
  EXPECT_EQ(e.policy.sensor_weights, (std::vector<double>{0, 1, 0.5}));
  EXPECT_TRUE(e.expert.monolithic);
  EXPECT_EQ(e.run_id, "42");  // a string field takes the text, even if numeric
  EXPECT_EQ(e.output, "quoted dir");
  EXPECT_EQ(e.regions.split_threshold, 64u);
  // null puts a field back to its default.
  EXPECT_EQ(LoadExperiment(file, {"policy.epsilon=null"}).policy.epsilon, PolicyParams{}.epsilon);
  std::filesystem::remove(file);
}

// Tests that malformed overrides, overrides through a non-object and
// overrides of unknown or ill-typed fields are refused and named.
TEST(ConfigTest, RefusesBadOverrides) {
  EXPECT_THAT(ErrorOf(std::nullopt, {"policy.epsilon"}), HasSubstr("policy.epsilon"));
  EXPECT_THAT(ErrorOf(std::nullopt, {"policy..epsilon=1"}), HasSubstr("empty field"));
  EXPECT_THAT(ErrorOf(std::nullopt, {"=1"}), HasSubstr("empty field"));
  const std::string through = ErrorOf(std::nullopt, {"steps=5", "steps.x=1"});
  EXPECT_THAT(through, HasSubstr("steps: "));
  EXPECT_THAT(through, HasSubstr("not an object"));
  EXPECT_THAT(ErrorOf(std::nullopt, {"steps.x=1"}), HasSubstr("steps: "));
  EXPECT_THAT(ErrorOf(std::nullopt, {"policy.epsilon.x=1"}), HasSubstr("policy.epsilon: "));
  EXPECT_THAT(ErrorOf(std::nullopt, {"policy=5", "policy.epsilon=0.1"}), HasSubstr("policy: "));
  EXPECT_THAT(ErrorOf(std::nullopt, {"policy.foo=1"}), HasSubstr("policy.foo: unknown field"));
  EXPECT_THAT(ErrorOf(std::nullopt, {"policy.epsilon=lots"}), HasSubstr("policy.epsilon"));
  EXPECT_THAT(ErrorOf(std::nullopt, {"expert.kind=KNNN"}), HasSubstr("expert.kind"));
  EXPECT_THAT(ErrorOf(std::nullopt, {"policy.epsilon=2"}), HasSubstr("policy.epsilon"));
}

// Tests that an unreadable or malformed file is named in the error.
TEST(ConfigTest, NamesAMissingOrBadFile) {
  const std::filesystem::path missing =
      std::filesystem::path(::testing::TempDir()) / "no_such_config_test.json";
  std::filesystem::remove(missing);
  const std::string what = ErrorOf(missing, {});
  EXPECT_THAT(what, HasSubstr(missing.string()));
  EXPECT_THAT(what, HasSubstr("No such file"));
  EXPECT_THAT(ErrorOf(std::filesystem::path(::testing::TempDir()), {}), HasSubstr("directory"));
  const auto bad = WriteTemp("config_test_bad.json", R"({"steps": 5,})");
  EXPECT_THAT(ErrorOf(bad, {}), HasSubstr(bad.string()));
  const auto list = WriteTemp("config_test_list.json", "[1, 2]");
  EXPECT_THAT(ErrorOf(list, {}), HasSubstr("JSON object"));
  const auto dup = WriteTemp("config_test_dup.json", R"({"runs":2,"runs":3})");
  const std::string dup_what = ErrorOf(dup, {});
  EXPECT_THAT(dup_what, HasSubstr("runs: "));
  EXPECT_THAT(dup_what, HasSubstr(dup.string()));
  const auto field = WriteTemp("config_test_field.json", R"({"progress":{"smoothing":1e6}})");
  EXPECT_THAT(ErrorOf(field, {}), HasSubstr("progress.smoothing"));
  for (const auto& p : {bad, list, dup, field}) std::filesystem::remove(p);
}

// Tests that MakeWorld gives the named world with its parameters.
TEST(ConfigTest, MakeWorldBuildsTheConfiguredWorld) {
  Experiment e;
  e.toy_room.max_distance = 2.0;
  const auto toy = MakeWorld(e);
  EXPECT_EQ(toy->spec().name, "toy_room");
  EXPECT_EQ(toy->spec().sensor_dim(), 1u);
  EXPECT_EQ(toy->spec().sensors.at(0).hi, 2.0);
  e.world = WorldKind::kPlayground;
  const auto playground = MakeWorld(e);
  EXPECT_EQ(playground->spec().name, "playground");
  EXPECT_EQ(playground->spec().sensor_dim(), 3u);
  EXPECT_EQ(playground->spec().motor_dim(), 5u);
  e.world = static_cast<WorldKind>(7);
  EXPECT_THROW(MakeWorld(e), ConfigError);
  e.world = WorldKind::kToyRoom;
  e.toy_room.max_distance = 0.0;
  try {
    MakeWorld(e);
    ADD_FAILURE() << "a toy room with max_distance 0 was built";
  } catch (const ConfigError& err) {
    EXPECT_EQ(err.field(), "toy_room.max_distance");
  }
}

// Tests that the world's names round-trip through the enum, and that any
// other name, or a value outside the enum, is refused on "world".
TEST(ConfigTest, WorldKindIsNamedOnlyAtTheEdges) {
  for (const WorldKind w : {WorldKind::kToyRoom, WorldKind::kPlayground, WorldKind::kDoorRoom}) {
    EXPECT_EQ(ParseWorldKind(ToString(w)), w);
    EXPECT_EQ(MakeWorld([w] {
                Experiment e;
                e.world = w;
                return e;
              }())
                  ->spec()
                  .name,
              ToString(w));
  }
  EXPECT_EQ(ToString(WorldKind::kToyRoom), "toy_room");
  EXPECT_EQ(ToString(WorldKind::kPlayground), "playground");
  EXPECT_EQ(ToString(WorldKind::kDoorRoom), "door_room");
  try {
    ParseWorldKind("Toy_Room");
    ADD_FAILURE() << "a misspelt world was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "world");
    EXPECT_STREQ(e.what(),
                 "world: unknown world \"Toy_Room\" (expected toy_room, playground or door_room)");
  }
  Experiment e;
  e.world = static_cast<WorldKind>(9);
  EXPECT_EQ(ToString(e.world), "unknown");
  ASSERT_TRUE(Invalid(e));
  EXPECT_EQ(Invalid(e)->field, "world");
  EXPECT_THROW(ToJson(e), ConfigError);
}

// Tests that Invalid(Experiment) names the first bad field by its JSON path,
// with each struct's reason, and that Validate throws exactly that.
TEST(ConfigTest, InvalidNamesTheFirstBadFieldByItsPath) {
  EXPECT_EQ(Invalid(Experiment{}), std::nullopt);
  EXPECT_EQ(Invalid(NonDefault()), std::nullopt);
  const auto what = [](const Experiment& e) -> std::string {
    const auto err = Invalid(e);
    return err ? err->field + ": " + err->reason : "";
  };
  Experiment e;
  e.regions.split_threshold = 1;
  EXPECT_EQ(what(e), "regions.split_threshold: must be at least 2, got 1");
  e.steps = 0;  // the top-level fields come first
  EXPECT_EQ(what(e), "steps: must be at least 1");
  e = {};
  e.toy_room.unlearnable_share = 1.2;
  EXPECT_EQ(what(e), "toy_room.unlearnable_share: must be in [0, 1) (got 1.2)");
  e.policy.epsilon = 2.0;  // the policy before the worlds
  EXPECT_EQ(what(e), "policy.epsilon: must be in [0, 1], got 2");
  e = {};
  e.world = WorldKind::kPlayground;
  e.playground.gaze_radius = 0.3;
  EXPECT_THAT(what(e), HasSubstr("playground.gaze_radius: 0.3 makes the objects' gaze discs"));
  e = {};
  e.policy.sensor_weights = {1, 2, 3};
  EXPECT_EQ(what(e),
            "policy.sensor_weights: must be empty or hold one weight per sensor of toy_room (1), "
            "got 3");
  e.world = WorldKind::kPlayground;
  EXPECT_EQ(what(e), "");
  e.progress.window = 0;
  try {
    Validate(e);
    ADD_FAILURE() << "window 0 was accepted";
  } catch (const ConfigError& err) {
    EXPECT_EQ(err.field(), "progress.window");
    EXPECT_STREQ(err.what(), "progress.window: must be in [1, 100000], got 0");
  }
}

}  // namespace
}  // namespace iac
