// The study's report: study.json and study.md (docs/study.md), written from
// each setting's result as the study goes; it runs nothing.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "services/experiments/study.h"

namespace iac::experiments {

// The times of study.md's f2 MSE columns: 2000 and 5000 where they come
// before the toy-room runs' last step, then that step (each once: a --quick
// study of 2000 steps has one column, t = 2000).
std::vector<std::uint64_t> StudyMseTimes(std::uint64_t toy_steps);

class StudyReport {
 public:
  explicit StudyReport(const StudyPlan& plan);

  // Adds a setting's rows and its study.json entry.
  void Add(const Setting& s, const SettingResult& r);
  // Writes study.json and study.md with the settings added so far.
  void WritePartial(const std::filesystem::path& out) const;
  // Writes the final study.json (with the wall time) and study.md (with its
  // header line and the wall time). Returns the text of study.md.
  std::string WriteFinal(const std::filesystem::path& out, double wall_seconds);

 private:
  void AddToyRow(const Setting& s, const ToyOutcome& t);
  void AddPlaygroundRow(const Setting& s, const PlayOutcome& p);
  std::string Tables() const;

  const StudyPlan& plan_;
  nlohmann::ordered_json results_;
  std::ostringstream toy_md_, play_md_;
};

}  // namespace iac::experiments
