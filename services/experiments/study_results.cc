#include "services/experiments/study_results.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "services/experiments/format.h"

namespace iac::experiments {
namespace {

using Json = nlohmann::ordered_json;
constexpr const char* kFormat = "iac-experiment study job result, version 1";

// Every field of RunRecord is written below: a new field (a new world's
// label, say) must be added to RecordJson and ReadRecord, else the collected
// tables would lose it. This fails to compile until then.
static_assert(sizeof(RunRecord) == sizeof(std::uint64_t) + sizeof(double) +
                                       3 * sizeof(std::size_t) + 8 * sizeof(std::vector<int>) +
                                       sizeof(std::vector<double>),
              "RunRecord changed: write and read its new fields in study_results.cc");

// The label arrays of a record, by their name in the file.
template <typename R>
auto Labels(R& r) {
  return std::vector<std::pair<const char*, decltype(&r.zone)>>{
      {"zone", &r.zone}, {"kind", &r.kind}, {"gaze", &r.gaze}, {"bite", &r.bite},
      {"bash", &r.bash}, {"area", &r.area}, {"door", &r.door}, {"open_room", &r.open_room}};
}

Json RecordJson(const RunRecord& r) {
  Json j;
  j["seed"] = r.seed;
  j["seconds"] = r.seconds;
  j["regions"] = r.regions;
  j["splits"] = r.splits;
  j["single_cuts"] = r.single_cuts;
  for (auto [name, v] : Labels(r)) {
    if (!v->empty()) j[name] = *v;
  }
  if (!r.mse.empty()) j["mse"] = r.mse;
  return j;
}

[[noreturn]] void Fail(const std::filesystem::path& file, const std::string& field,
                       const std::string& what) {
  throw std::runtime_error(file.string() + ": " + field + ": " + what);
}

// j[key] converted to T, or an error naming the file and the field.
template <typename T>
T Get(const Json& j, const char* key, const std::filesystem::path& file, const std::string& at) {
  const std::string field = at + key;
  if (!j.contains(key)) Fail(file, field, "missing");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    Fail(file, field, "malformed (" + j.at(key).dump().substr(0, 40) + ")");
  }
}

RunRecord ReadRecord(const Json& j, const std::filesystem::path& file, const std::string& at) {
  RunRecord r;
  r.seed = Get<std::uint64_t>(j, "seed", file, at);
  r.seconds = Get<double>(j, "seconds", file, at);
  r.regions = Get<std::size_t>(j, "regions", file, at);
  r.splits = Get<std::size_t>(j, "splits", file, at);
  r.single_cuts = Get<std::size_t>(j, "single_cuts", file, at);
  for (auto [name, v] : Labels(r)) {
    if (j.contains(name)) *v = Get<std::vector<int>>(j, name, file, at);
  }
  if (j.contains("mse")) r.mse = Get<std::vector<double>>(j, "mse", file, at);
  return r;
}

// Throws when `got`'s field differs from `want`'s.
template <typename T>
void Expect(const Json& j, const char* key, const T& want, const std::filesystem::path& file) {
  if (Get<T>(j, key, file, "") != want) {
    Fail(file, key, "is " + j.at(key).dump() + ", the plan's job has " + Json(want).dump());
  }
}

void ExpectConfig(const Json& j, const Experiment& want, const std::filesystem::path& file) {
  const Json expected = Json::parse(ToJson(want));
  const Json got = Get<Json>(j, "config", file, "");
  if (got == expected) return;
  const auto patch = nlohmann::json::diff(nlohmann::json(expected), nlohmann::json(got));
  const std::string path = patch.empty() ? "" : patch[0].value("path", "");
  Fail(file, "config" + path, "differs from the plan's (the job ran another config)");
}

}  // namespace

void WriteJobResult(const std::filesystem::path& file, const JobResult& r) {
  Json j;
  j["format"] = kFormat;
  j["job"] = r.job;
  j["config"] = Json::parse(ToJson(r.config));
  j["first_seed"] = r.first_seed;
  j["runs"] = r.runs;
  j["eval_period"] = r.eval_period;
  j["evaluated"] = r.evaluated;
  j["wall_seconds"] = r.wall_seconds;
  j["records"] = Json::array();
  for (const RunRecord& rec : r.records) j["records"].push_back(RecordJson(rec));
  const std::filesystem::path tmp = file.string() + ".tmp";
  WriteText(tmp, j.dump() + "\n");
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw std::runtime_error(file.string() + ": cannot write: " + ec.message());
}

JobResult ReadJobResult(const std::filesystem::path& file, const JobResult& want) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot read");
  Json j;
  try {
    j = Json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(file.string() + ": not JSON: " + e.what());
  }
  Expect<std::string>(j, "format", kFormat, file);
  Expect(j, "job", want.job, file);
  ExpectConfig(j, want.config, file);
  Expect(j, "first_seed", want.first_seed, file);
  Expect(j, "runs", want.runs, file);
  Expect(j, "eval_period", want.eval_period, file);
  Expect(j, "evaluated", want.evaluated, file);
  JobResult r = want;
  r.wall_seconds = Get<double>(j, "wall_seconds", file, "");
  const Json recs = Get<Json>(j, "records", file, "");
  if (!recs.is_array() || recs.size() != want.runs) Fail(file, "records", "not one per run");
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const std::string at = "records[" + std::to_string(i) + "].";
    r.records.push_back(ReadRecord(recs[i], file, at));
    if (r.records.back().seed != want.first_seed + i) Fail(file, at + "seed", "out of order");
  }
  return r;
}

}  // namespace iac::experiments
